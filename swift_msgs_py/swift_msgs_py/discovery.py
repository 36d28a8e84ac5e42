"""Where DDS discovery looks unless the user says otherwise: this machine only, so a tool
run from a laptop on a shared network never announces itself there (docs/design.md,
"Command line"). The one home of that rule: swift-launch, swift-fdi and the benchmarks."""

from __future__ import annotations

from collections.abc import MutableMapping

#: The default of ``ROS_AUTOMATIC_DISCOVERY_RANGE`` for the project's own entry points.
DISCOVERY_RANGE_DEFAULT = 'LOCALHOST'


def discovery_defaults(env: MutableMapping[str, str]) -> MutableMapping[str, str]:
    """Set ``ROS_AUTOMATIC_DISCOVERY_RANGE`` to :data:`DISCOVERY_RANGE_DEFAULT` in ``env``
    unless it is set already (the user's choice wins); ``env``, for chaining."""
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', DISCOVERY_RANGE_DEFAULT)
    return env
