"""The demo's plot from a recorded SIL flight, with the nodes' statuses as the demo heard
them (read back from the bag's /diagnostics), and a gap cut into the recording."""

from __future__ import annotations

from pathlib import Path
import shutil
from types import SimpleNamespace

from support import live_transitions
from swift_fdi.live.demo import DemoConfig, plot_demo
from swift_fdi.live.graph import StatusRecord

BAGS = Path(__file__).resolve().parents[2] / 'bags'


def test_the_demo_plot_draws_the_flight_and_the_levels(tmp_path):
    bag = BAGS / 'sil_elevator_loe50_closed_loop'
    statuses = {
        task: [StatusRecord(t, level, '', {}) for t, level in changes]
        for task, changes in live_transitions(bag).items()
    }
    path = plot_demo(
        shutil.copytree(bag, tmp_path / 'bag'),
        SimpleNamespace(statuses=statuses),
        DemoConfig(fault_time_s=120.0),
        tmp_path / 'demo.png',
    )
    assert path.stat().st_size > 50_000
