"""The monitors' false-alarm budget: the one rate every alarm threshold is set from.

The effectiveness estimator's threshold (Lorden's bound for its CUSUM-like statistic), the
residual SVMs' alarm rule (calibrated on nominal flights, ``learn/alarm_rule.py``), the
scorecard oracle's threshold and the scorecard's false-alarm target all read it here.
"""

from __future__ import annotations

#: False alarms per flight-hour a monitor may raise (issue 16; the scorecard asks for its
#: one-sided 95 % upper bound to be within it).
FA_BUDGET_PER_HOUR = 0.1
