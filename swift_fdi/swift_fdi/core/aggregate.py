"""The diagnostics tree: every status heard on ``/diagnostics``, grouped by vehicle and
subsystem as diagnostic_aggregator's analyzers group them, and STALE once it stops coming.

A status is filed under ``/<vehicle>/<subsystem>/<item>``: the vehicle is its hardware_id's
first part (``swift/elevator`` -> ``swift``), the subsystem and item come from
:data:`swift_msgs_py.names.DIAG_TREE` by the status's task (``other`` and the status's own
name otherwise). Each group's level is its worst child's (OK < WARN < ERROR < STALE,
DiagnosticStatus's order), so a dead node shows at the top of the tree. Times are the
receiver's steady clock: a dead simulator stops sim time, and a status that stops must still
turn STALE.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from swift_msgs_py.levels import ERROR, HEARTBEAT_S, OK, STALE, STALE_AFTER_HEARTBEATS, WARN
from swift_msgs_py.names import DIAG_TREE, status_task

from swift_fdi.core.status import check_stale_after

LEVEL_WORDS = {OK: 'OK', WARN: 'Warning', ERROR: 'Error', STALE: 'Stale'}
#: A status unheard for this long (s) is STALE: three heartbeats (1.5 s), so a node that
#: died shows within 2 s and one late status does not (ROS's diagnostic_aggregator: 5 s).
STALE_AFTER_S = STALE_AFTER_HEARTBEATS * HEARTBEAT_S


@dataclass
class Entry:
    """The last status of one name, and when it came (receiver's clock, s)."""

    name: str
    hardware_id: str
    level: int
    message: str
    values: dict[str, str]
    received_s: float


@dataclass
class Node:
    """One line of the tree: a path, its level and message, its values, its hardware id."""

    path: str
    level: int
    message: str
    hardware_id: str = ''
    values: dict[str, str] = field(default_factory=dict)


def vehicle_of(hardware_id: str) -> str:
    """The vehicle a hardware id names (its first path part; ``unknown`` if empty)."""
    return hardware_id.split('/')[0] or 'unknown'


class Aggregator:
    """The tree of the statuses heard; :meth:`heard` each one, :meth:`tree` on a timer."""

    def __init__(self, stale_after_s: float = STALE_AFTER_S) -> None:
        self.stale_after_s = check_stale_after(stale_after_s)
        self.entries: dict[tuple[str, str], Entry] = {}

    def heard(
        self,
        name: str,
        hardware_id: str,
        level: int,
        message: str,
        values: dict[str, str],
        received_s: float,
    ) -> None:
        """One status as received; a later one of the same name and vehicle replaces it."""
        key = (vehicle_of(hardware_id), name)
        self.entries[key] = Entry(name, hardware_id, int(level), message, values, received_s)

    def tree(self, now_s: float) -> list[Node]:
        """Every vehicle, subsystem and item, parents before children, each with its level."""
        items: dict[str, dict[str, list[Node]]] = {}
        for (vehicle, name), e in sorted(self.entries.items()):
            subsystem, item = DIAG_TREE.get(status_task(name), ('other', name))
            age = now_s - e.received_s
            if age > self.stale_after_s:
                last = LEVEL_WORDS.get(e.level, str(e.level))
                level, message = STALE, f'no status for {age:.1f} s (last: {last} {e.message})'
            else:
                level, message = e.level, e.message
            node = Node(f'/{vehicle}/{subsystem}/{item}', level, message, e.hardware_id, e.values)
            items.setdefault(vehicle, {}).setdefault(subsystem, []).append(node)
        out = []
        for vehicle, subsystems in items.items():
            groups = []
            for subsystem, children in subsystems.items():
                groups.append((_summary(f'/{vehicle}/{subsystem}', children), children))
            out.append(_summary(f'/{vehicle}', [g for g, _ in groups]))
            for group, children in groups:
                out += [group, *children]
        return out


def _summary(path: str, children: list[Node]) -> Node:
    """A group: its worst child's level, and which children are at it."""
    level = max(c.level for c in children)
    if level == OK:
        return Node(path, OK, 'OK')
    worst = [c.path.rsplit('/', 1)[-1] for c in children if c.level == level]
    return Node(path, level, f'{LEVEL_WORDS.get(level, level)}: {", ".join(worst)}')
