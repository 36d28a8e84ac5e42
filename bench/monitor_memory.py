"""What a monitor process's memory is made of: the resident set after each thing the composed
monitor container (``monitor_container``) loads, in the order it loads them.

Issue 20 asks for the composed monitors in <= 150 MB. ``bench/graph_latency.py`` measures the
container itself (``rss_mb_total``); this says where that goes, so the target can be judged
against what each part costs. One fresh interpreter takes the steps in turn and reads its own
``VmRSS`` (``/proc/self/status``) after each:

* ``python``: the bare interpreter (the baseline of the ratios);
* ``rclpy_node``: numpy, rclpy and the graph's messages, an initialised context and one node
  (a Fast DDS participant): what every node process holds;
* ``svm_posteriors``: the three shipped SVM posteriors loaded as the SVM nodes load them
  (plain numpy, no scikit-learn, joblib or numba);
* ``scipy``: scipy.linalg and scipy.optimize, which the estimator designs its filters with;
* ``numba_import``: numba imported;
* ``estimator``: the effectiveness estimator built for a flight (light turbulence, 15 m/s,
  both surfaces) and stepped one sample: its numba kernels loaded from numba's cache.

A second interpreter measures numba's fixed cost apart from the estimator: numba imported,
then one trivial ``cache=True`` kernel (``x + 1``) called, compiled in a first process and
loaded from the cache in the measured one (``numba_first_kernel_mb``: what the first use of
any cached kernel costs, the LLVM back end and numba's compiler, whatever the kernel).

Prints readable lines, then, as its last line, one JSON object: ``rss_mb_<step>``,
``delta_mb_<step>``, ``numba_import_mb``, ``numba_first_kernel_mb``, ``numba_total_mb``
(import plus first kernel), ``without_numba_mb`` (the container's stack less numba's cost)
and ``<step>_vs_python`` (ratios to the bare interpreter of the same run).

Run: ``.venv/bin/python bench/monitor_memory.py``. No DDS traffic (the node joins domain 93).
"""

from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys
import tempfile

#: The steps, in order, as code run in one interpreter; each ends by reporting its VmRSS.
STEPS: list[tuple[str, str]] = [
    ('python', 'pass'),
    (
        'rclpy_node',
        'import numpy, rclpy\n'
        'from sensor_msgs.msg import Imu, JointState\n'
        'from diagnostic_msgs.msg import DiagnosticArray\n'
        'rclpy.init(domain_id=93)\n'
        'node = rclpy.create_node("memory_probe")',
    ),
    (
        'svm_posteriors',
        'from swift_fdi.core.posterior import SHIPPED_MODEL_DIR, load_posterior\n'
        'models = [load_posterior(SHIPPED_MODEL_DIR, m) for m in '
        '("elevator", "aileron", "isolator")]',
    ),
    ('scipy', 'import scipy.linalg, scipy.optimize'),
    ('numba_import', 'import numba'),
    (
        'estimator',
        'from swift_fdi.estimation.bank import EffectivenessEstimator\n'
        'est = EffectivenessEstimator.for_flight(15.0, "light", (0.1,) * 3 + (0.01,) * 3, '
        '50.0, surfaces=("elevator", "aileron"))\n'
        'm = est.model\n'
        'est.update(m.u0[None, :4].copy(), m.y0[None, :6].copy())',
    ),
]

REPORT = (
    'def _rss(tag):\n'
    '    for line in open("/proc/self/status"):\n'
    '        if line.startswith("VmRSS"):\n'
    '            print(tag, int(line.split()[1]) / 1024, flush=True)\n'
)

KERNEL = 'import numba\n\n@numba.njit(cache=True)\ndef plus_one(x):\n    return x + 1.0\n'


def run(code: str, cwd: str | None = None) -> dict[str, float]:
    """Run ``code`` in a fresh interpreter; the (tag, MB) pairs it printed."""
    out = subprocess.run(
        [sys.executable, '-c', code], capture_output=True, text=True, cwd=cwd, check=False
    )
    if out.returncode != 0:
        raise SystemExit(f'monitor_memory: a probe failed: {out.stderr.strip().splitlines()[-1]}')
    pairs = (line.split() for line in out.stdout.splitlines() if line.strip())
    return {tag: float(mb) for tag, mb in pairs}


def measure_steps() -> dict[str, float]:
    """VmRSS (MB) after each of :data:`STEPS`, in one interpreter."""
    code = REPORT + ''.join(f'{body}\n_rss("{tag}")\n' for tag, body in STEPS)
    return run(code)


def measure_numba_kernel() -> dict[str, float]:
    """VmRSS after importing numba, and after a trivial cached kernel's first call."""
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, 'probe_kernel.py').write_text(KERNEL)
        code = (
            REPORT
            + 'import numpy\nimport numba\n_rss("numba")\n'
            + 'import probe_kernel\nprobe_kernel.plus_one(1.0)\n_rss("kernel")\n'
        )
        run(code, cwd=tmp)  # compiles and writes the cache
        return run(code, cwd=tmp)  # loads it, as a node does


def main() -> None:
    steps = measure_steps()
    kernel = measure_numba_kernel()
    figures: dict[str, float] = {}
    prev = None
    for tag, _ in STEPS:
        figures[f'rss_mb_{tag}'] = round(steps[tag], 1)
        figures[f'delta_mb_{tag}'] = round(steps[tag] - (prev if prev is not None else 0.0), 1)
        figures[f'{tag}_vs_python'] = round(steps[tag] / steps['python'], 2)
        prev = steps[tag]
    figures['numba_import_mb'] = round(steps['numba_import'] - steps['scipy'], 1)
    figures['numba_first_kernel_mb'] = round(kernel['kernel'] - kernel['numba'], 1)
    figures['numba_total_mb'] = round(
        figures['numba_import_mb'] + figures['numba_first_kernel_mb'], 1
    )
    figures['without_numba_mb'] = round(steps['estimator'] - figures['numba_total_mb'], 1)
    for tag, _ in STEPS:
        print(f'{tag:>16}: {steps[tag]:7.1f} MB  (+{figures[f"delta_mb_{tag}"]:.1f})')
    print(
        f'numba: {figures["numba_import_mb"]} MB to import, {figures["numba_first_kernel_mb"]} '
        f'MB at the first call of any cached kernel; the stack without it '
        f'{figures["without_numba_mb"]} MB (target of the composed monitors: 150)'
    )
    print(json.dumps(figures))


if __name__ == '__main__':
    main()
