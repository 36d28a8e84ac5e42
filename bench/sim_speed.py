"""Simulator speed against JSBSim, measured side by side in one run.

Prints a few readable lines, then, as its last line, one JSON object:

* ``single_rtf``: real-time factor of one 180 s SWIFT flight at 200 Hz (closed loop, light
  turbulence, default pilot inputs), best of 3 after the one-off numba compilation;
* ``jsbsim_rtf``: JSBSim (C++, pip ``jsbsim``) stepping its bundled c172x for 180 s at the
  same 200 Hz from Python (``FGFDMExec.run`` per step), best of 3;
* ``batch_flight_s_per_s``: aggregate flight-seconds per wall-second for a batch of
  ``--flights`` (200) such flights through ``simulate_batch`` on all cores, each saved to disk,
  on threads (the default; the kernels release the interpreter); the same batch on worker
  processes first (``batch_vs_jsbsim_processes``, ``threads_vs_processes``);
* ``single_vs_jsbsim``, ``batch_vs_jsbsim``: the ratios; ``batch_peak_rss_mb``: the sum of the
  peak resident memory of this process and its worker processes.

Run: ``.venv/bin/python bench/sim_speed.py [--flights 200]``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import tempfile
import time

DURATION_S = 180.0
RATE_HZ = 200.0


def _vm_hwm_mb(pid: int) -> float:
    try:
        for line in Path(f'/proc/{pid}/status').read_text().splitlines():
            if line.startswith('VmHWM:'):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def _children(pid: int) -> list[int]:
    out = []
    for task in Path(f'/proc/{pid}/task').glob('*'):
        try:
            out += [int(c) for c in (task / 'children').read_text().split()]
        except OSError:
            continue
    return out


def _descendants(pid: int) -> list[int]:
    todo, seen = [pid], []
    while todo:
        p = todo.pop()
        kids = _children(p)
        seen += kids
        todo += kids
    return seen


def swift_scenario(seed: int = 0):
    from swift_control.lqr import design_controller
    from swift_sim.scenario import CLOSED_LOOP_SPEED_MPS, Scenario

    return Scenario(
        duration_s=DURATION_S,
        physics_rate_hz=RATE_HZ,
        airspeed_mps=CLOSED_LOOP_SPEED_MPS,
        controller=design_controller('lqr', CLOSED_LOOP_SPEED_MPS),
        turbulence='light',
        seed=seed,
        name=f'bench_{seed}',
    )


def time_single(repeats: int = 3) -> tuple[float, float]:
    from swift_sim.flight import simulate

    sc = swift_scenario()
    t0 = time.perf_counter()
    simulate(sc).raise_for_status()  # compiles (or loads the cache) once
    first = time.perf_counter() - t0
    best = min(_timed(lambda: simulate(sc).raise_for_status()) for _ in range(repeats))
    return DURATION_S / best, first


def time_jsbsim(repeats: int = 3) -> float:
    import jsbsim

    def fly() -> None:
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        fdm.load_model('c172x')
        fdm.set_dt(1.0 / RATE_HZ)
        fdm['ic/h-sl-ft'] = 5000.0
        fdm['ic/vc-kts'] = 95.0
        fdm['ic/gamma-deg'] = 0.0
        fdm.run_ic()
        fdm['propulsion/set-running'] = -1
        fdm['fcs/throttle-cmd-norm'] = 0.65
        fdm['fcs/elevator-cmd-norm'] = -0.05
        steps = int(DURATION_S * RATE_HZ)
        t0 = time.perf_counter()
        for _ in range(steps):
            fdm.run()
        fly.elapsed = time.perf_counter() - t0
        if fdm['position/h-agl-ft'] <= 0:
            raise RuntimeError('JSBSim reference flight hit the ground')

    best = float('inf')
    for _ in range(repeats):
        fly()
        best = min(best, fly.elapsed)
    return DURATION_S / best


def time_batch(n_flights: int, prefer: str) -> tuple[float, float, int]:
    from swift_sim.batch import simulate_batch

    scenarios = [swift_scenario(seed) for seed in range(n_flights)]
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        index = simulate_batch(scenarios, out_dir=tmp, n_jobs=-1, progress=True, prefer=prefer)
        wall = time.perf_counter() - t0
        ok = sum(e['status'] == 'ok' for e in index)
    pids = [os.getpid(), *_descendants(os.getpid())]
    rss = sum(_vm_hwm_mb(p) for p in pids)
    return n_flights * DURATION_S / wall, rss, ok


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--flights', type=int, default=200)
    args = parser.parse_args()
    single_rtf, first_s = time_single()
    print(f'SWIFT single flight: RTF {single_rtf:.0f} (first call incl. compile {first_s:.1f} s)')
    jsb_rtf = time_jsbsim()
    print(f'JSBSim c172x:        RTF {jsb_rtf:.0f}')
    proc_rate, proc_rss, proc_ok = time_batch(args.flights, 'processes')
    print(
        f'batch of {args.flights} on worker processes: {proc_rate:.0f} flight-s/s, {proc_ok} ok, '
        f'peak RSS {proc_rss:.0f} MB'
    )
    batch_rate, rss, ok = time_batch(args.flights, 'threads')
    print(
        f'batch of {args.flights} on threads (the default): {batch_rate:.0f} flight-s/s, {ok} ok, '
        f'peak RSS {rss:.0f} MB'
    )
    result = {
        'single_rtf': round(single_rtf, 1),
        'jsbsim_rtf': round(jsb_rtf, 1),
        'single_vs_jsbsim': round(single_rtf / jsb_rtf, 2),
        'batch_flight_s_per_s': round(batch_rate, 1),
        'batch_vs_jsbsim': round(batch_rate / jsb_rtf, 2),
        'batch_peak_rss_mb': round(rss, 1),
        'batch_flights': args.flights,
        'batch_flights_ok': ok,
        'batch_vs_jsbsim_processes': round(proc_rate / jsb_rtf, 2),
        'batch_flights_ok_processes': proc_ok,
        'threads_vs_processes': round(batch_rate / proc_rate, 2),
        'cpu_count': os.cpu_count(),
    }
    print(json.dumps(result))


if __name__ == '__main__':
    main()
