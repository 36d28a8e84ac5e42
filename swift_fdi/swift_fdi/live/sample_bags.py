"""The sample bags under ``bags/``: SIL flights recorded from the graph, and real ALFA flights.

``swift-fdi sample-bags --out bags [--alfa PATH]`` (``make bags``) regenerates them all: four
150 s SIL flights of the graph over DDS, recorded as ``make demo`` records (the raw and
actual-surface streams, the commands and every node's /diagnostics; /clock and odometry are
left out to keep ``bags/`` small), and, given the ALFA folder, the converted real flights.
``sample_bags.json`` beside them holds each flight's configuration and what the live
monitors said.
"""

from __future__ import annotations

import json
from pathlib import Path
import tempfile

from swift_msgs_py.names import (
    ACTUATOR_COMMAND_TOPIC,
    ACTUATOR_DEMAND_TOPIC,
    ACTUATOR_STATE_TOPIC,
    DIAGNOSTICS_TOPIC,
    IMU_TOPIC,
)

from swift_fdi.live.demo import DemoConfig, run_demo

#: Recorded topics of the SIL sample bags.
SAMPLE_TOPICS = [
    IMU_TOPIC,
    ACTUATOR_COMMAND_TOPIC,
    ACTUATOR_DEMAND_TOPIC,
    ACTUATOR_STATE_TOPIC,
    DIAGNOSTICS_TOPIC,
]
#: The SIL flights: name -> configuration (fault at the paper's 120 s, flown to 150 s).
SIL_FLIGHTS: dict[str, DemoConfig] = {
    'sil_nominal': DemoConfig(loss_of_effectiveness=0.0),
    'sil_elevator_loe50_closed_loop': DemoConfig(),
    'sil_elevator_loe50_open_loop': DemoConfig(open_loop=True, excitation='elevator'),
    'sil_aileron_loe15': DemoConfig(surface='aileron', loss_of_effectiveness=0.15),
}
#: The ALFA flights shipped (the only elevator failure, an aileron failure, a fault-free one).
ALFA_FLIGHTS = (
    'carbonZ_2018-09-11-14-41-51_elevator_failure',
    'carbonZ_2018-09-11-17-27-13_2_both_ailerons_failure',
    'carbonZ_2018-09-11-14-41-38_no_failure',
)


def make_sample_bags(out: Path, alfa: Path | None = None, log=print) -> dict:
    """Record the SIL flights (and convert the ALFA ones) into ``out``; the index written."""
    from swift_fdi.alfa.flights import CITATION, import_flights

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    index_path = out / 'sample_bags.json'
    index = json.loads(index_path.read_text()) if index_path.exists() else {}
    for name, cfg in SIL_FLIGHTS.items():
        bag = out / name
        if bag.exists():
            log(f'{bag} exists: kept (remove it to record it again)')
            continue
        log(f'recording {bag} ...')
        # open loop: no controller, so no commands to record (nor to wait for)
        topics = [t for t in SAMPLE_TOPICS if not (cfg.open_loop and t == ACTUATOR_COMMAND_TOPIC)]
        with tempfile.TemporaryDirectory() as work:
            summary = run_demo(cfg, Path(work), bag, log=lambda _: None, topics=topics)
        index[name] = {
            'config': summary['config'],
            'monitors': summary['monitors'],
            'isolation': summary.get('isolation'),
            'messages': summary['bag_messages'],
        }
        log('  ' + '; '.join(summary['lines'][1:4]))
    if alfa is not None:
        for flight in ALFA_FLIGHTS:
            if (out / flight).exists():
                log(f'{out / flight} exists: kept')
                continue
            import_flights(Path(alfa) / flight, out, log=log)
            index[flight] = {'source': 'ALFA', 'citation': CITATION}
    index_path.write_text(json.dumps(index, indent=1, sort_keys=True) + '\n')
    return index
