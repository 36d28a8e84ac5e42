"""The ALFA study (``swift-fdi alfa-eval``): the health monitors on real ALFA flights,
scored as the published detector was (Keipour, Mousaei, Scherer, ICRA 2019, arXiv:1907.00511).

Two monitors, each the class a node or replay runs, and the two together (an alarm from
either):

* the control-response monitor (:class:`swift_fdi.core.residual.ResponseMonitor`) on the
  autopilot's commanded vs measured roll, pitch and yaw, what the anchor reads;
* the servo-output monitor (:class:`swift_fdi.core.servo_output.ServoOutputMonitor`) on the
  surface outputs in ``/mavros/rc/out``. ALFA emulates its surface failures by overriding
  those outputs, so they show the held surface; on a real aircraft this is what servo
  position feedback would give, and a surface jammed behind a working servo would not show.

Leave one flight out: for each flight, scales, thresholds and hyperparameters are chosen on
the other flights only, then the monitors run over the held-out flight sample by sample. A
fault flight is correct when the first alarm comes after the onset; a fault-free flight when
it raises none. Surface failures (elevator, aileron, rudder) and fault-free flights make the
headline figures, as in the anchor; engine failures are scored as their own group.

The modules, in the order the evaluation runs: :mod:`.flights` (reading CSV folders or
converted bags, ``import-alfa``), :mod:`.signals`, :mod:`.fit`, :mod:`.score`,
:mod:`.baseline`, :mod:`.report`.
"""
