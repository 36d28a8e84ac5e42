"""Batch generation of flights with joblib, with a progress bar, saved as one folder.

A batch folder holds one ``.npz`` per flight (the format of :meth:`Flight.save`) named
``<index>_<scenario name>.npz`` and ``batch.json``, an index of the files with each flight's
status, end time and scenario. Flights run through ``joblib.Parallel``, so a
``joblib.parallel_config(backend=...)`` context (e.g. dask or ray) spreads a batch over more
machines without changing this code.

Without such a context the flights run on threads (``prefer='threads'``): the flight kernel
releases the interpreter (``nogil``), so threads fly in parallel without starting worker
processes or pickling each flight back (``prefer='processes'`` keeps the old way).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
import json
from pathlib import Path

import joblib
from tqdm.auto import tqdm

from swift_sim.airframe import SWIFT, Airframe
from swift_sim.flight import Flight, simulate
from swift_sim.scenario import Scenario

INDEX_FILE = 'batch.json'


def _fly(scenario: Scenario, airframe: Airframe, out_dir: str | None, index: int) -> dict | Flight:
    flight = simulate(scenario, airframe)
    if out_dir is None:
        return flight
    name = f'{index:05d}_{scenario.name}.npz'
    flight.save(Path(out_dir) / name)
    return {
        'file': name,
        'name': scenario.name,
        'status': flight.status,
        'end_time_s': flight.end_time_s,
        'samples': len(flight),
    }


def simulate_batch(
    scenarios: Sequence[Scenario],
    out_dir: str | Path | None = None,
    n_jobs: int = -1,
    progress: bool = True,
    airframe: Airframe = SWIFT,
    prefer: str = 'threads',
) -> list[Flight] | list[dict]:
    """Fly every scenario. With ``out_dir``, write the batch folder and return its index
    entries (memory stays flat however many flights); without, return the flights.
    ``prefer``: ``threads`` or ``processes``, joblib's hint when no backend is configured."""
    scenarios = list(scenarios)
    if not scenarios:
        raise ValueError('simulate_batch: no scenarios given')
    if prefer not in ('threads', 'processes'):
        raise ValueError(f'simulate_batch: prefer must be threads or processes, not {prefer!r}')
    target = None
    if out_dir is not None:
        target = Path(out_dir)
        target.mkdir(parents=True, exist_ok=True)
    jobs = (
        joblib.delayed(_fly)(sc, airframe, None if target is None else str(target), i)
        for i, sc in enumerate(scenarios)
    )
    parallel = joblib.Parallel(n_jobs=n_jobs, return_as='generator', batch_size=4, prefer=prefer)
    results = list(
        tqdm(
            parallel(jobs),
            total=len(scenarios),
            desc='flights',
            unit='flight',
            disable=not progress,
        )
    )
    if target is not None:
        index = [
            {**entry, 'scenario': sc.to_dict()}
            for entry, sc in zip(results, scenarios, strict=True)
        ]
        tmp = target / (INDEX_FILE + '.part')
        tmp.write_text(json.dumps({'format_version': 1, 'flights': index}, indent=1))
        tmp.replace(target / INDEX_FILE)
    return results


def iter_batch(batch_dir: str | Path) -> Iterator[Flight]:
    """Load the flights of a batch folder one at a time, in index order."""
    batch_dir = Path(batch_dir)
    index_path = batch_dir / INDEX_FILE
    if not index_path.is_file():
        raise ValueError(f'{batch_dir}: not a flight batch (no {INDEX_FILE})')
    try:
        entries = json.loads(index_path.read_text())['flights']
    except (json.JSONDecodeError, KeyError) as exc:
        raise ValueError(f'{index_path}: malformed batch index ({exc})') from exc
    for entry in entries:
        yield Flight.load(batch_dir / entry['file'])


def load_batch(batch_dir: str | Path) -> list[Flight]:
    """All flights of a batch folder."""
    return list(iter_batch(batch_dir))
