"""Compilation options shared by every numba kernel of the simulator.

``cache=True`` keeps compiled code beside the sources (``__pycache__``), so only the first
run on a machine pays the compile time (a few seconds). numba checks a cached kernel against
its own file only: after editing a kernel that another file's kernel calls, ``make clean``
(it deletes the ``*.nbi``/``*.nbc`` caches). ``error_model='numpy'`` and fast-math
flags without ``nnan``/``ninf`` let LLVM vectorise and contract arithmetic while the
non-finite checks of the flight status stay exact. ``nogil`` lets the kernels run while other
threads hold the interpreter, so a batch of flights runs on threads (:mod:`swift_sim.batch`).
Set ``NUMBA_DISABLE_JIT=1`` to debug the kernels as plain Python.
"""

JIT: dict = {
    'cache': True,
    'error_model': 'numpy',
    'fastmath': {'contract', 'afn', 'reassoc', 'nsz', 'arcp'},
    'nogil': True,
}
