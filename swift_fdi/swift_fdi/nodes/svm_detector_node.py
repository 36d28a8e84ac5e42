"""The ``svm_detector`` node: one actuator's SVM fault detector on the filtered IMU stream.

One executable, one instance per surface (parameter ``surface``: elevator or aileron), each
loading its model (joblib, checked against the manifest's sha256) and publishing the
DiagnosticStatus of docs/design.md on ``/diagnostics``: immediately when the level changes, and
every ``status_period_s`` in any case. The decision logic is
:class:`swift_fdi.core.monitor.DetectorMonitor`.
"""

from __future__ import annotations

from sensor_msgs.msg import Imu, JointState
from swift_msgs_py.in_process import InProcessBus
from swift_msgs_py.names import (
    ACTUATOR_COMMAND_TOPIC,
    DETECTOR_DIAG,
    DETECTOR_STATUS_TOPIC,
    TURBULENCE_LEVELS,
)
from swift_msgs_py.node import relative, spin_node, status_identity
from swift_msgs_py.params import Param
from swift_msgs_py.qos import COMMAND_QOS, SENSOR_SUBSCRIBER_QOS

from swift_fdi.core.monitor import COMMANDS_TIMEOUT_S, PERSISTENCE, THRESHOLD, DetectorMonitor
from swift_fdi.nodes.base import (
    AUTOSTART,
    FEATURES,
    LATCH_PARAM,
    MODEL_DIR,
    STALE_AFTER,
    STATUS_PERIOD,
    MonitorNode,
)
from swift_msgs_py import conversions as cv

#: The node's parameters (docs/design.md "Parameters"; config/fdi.yaml holds each default).
PARAMS = (
    Param(
        'surface',
        'elevator',
        'the surface this detector watches',
        choices=tuple(DETECTOR_DIAG),
        at_configure=True,
    ),
    MODEL_DIR,
    FEATURES,
    Param('model', '', "the model's name in the manifest; empty = the surface", at_configure=True),
    Param(
        'monitor_name',
        '',
        "the status's task (its name after '<node>: '); empty = <surface> actuator",
        at_configure=True,
    ),
    Param(
        'hardware_id',
        '',
        "the status's hardware_id; empty = <vehicle>/<surface>",
        at_configure=True,
    ),
    Param(
        'turbulence',
        'light',
        "turbulence level the flight expects (the effectiveness estimator's): which of the "
        "model's alarm rules runs (residual models carry one per level)",
        choices=TURBULENCE_LEVELS,
        at_configure=True,
    ),
    Param(
        'threshold',
        0.0,
        "P(fault) above which a sample counts towards an alarm; 0 = the model's own (its "
        f"manifest's alarm rule, set from the false-alarm budget; {THRESHOLD:g} without one)",
        read_only=False,
        minimum=0.0,
        maximum=1.0,
    ),
    Param(
        'persistence',
        0,
        'samples above (below) the threshold for this many periods of the model rate raise '
        f"(clear) the alarm; 0 = the model's own ({PERSISTENCE} without one)",
        read_only=False,
        minimum=0,
        maximum=100000,
    ),
    STALE_AFTER,
    Param(
        'commands_timeout',
        COMMANDS_TIMEOUT_S,
        'seconds without an actuator command, once commands were heard, before the detector '
        'says WARN no actuator commands and withholds its verdict (its model is of the closed '
        'loop: a dead controller is not an actuator fault); 0 = never',
        read_only=False,
        minimum=0.0,
    ),
    LATCH_PARAM,
    STATUS_PERIOD,
    AUTOSTART,
    Param(
        'status_every_sample',
        False,
        'a status for every sample, stamped with its time (benchmarks, debugging; not for '
        'flight: /diagnostics traffic at the IMU rate)',
        read_only=False,
    ),
)


class SvmDetector(MonitorNode):
    """Classifies every filtered sample; publishes the detector's status."""

    def __init__(self, bus: InProcessBus | None = None, **node_kwargs) -> None:
        #: (threshold, persistence) of the loaded model's manifest, what 0 stands for
        self.model_rule: tuple[float, int] = (THRESHOLD, PERSISTENCE)
        super().__init__('svm_detector', PARAMS, bus, **node_kwargs)

    def appliers(self) -> dict:
        return {
            **super().appliers(),
            'threshold': lambda x: self.on_monitor(
                lambda m: m.configure(threshold=x or self.model_rule[0])
            ),
            'persistence': lambda x: self.on_monitor(
                lambda m: m.configure(persistence=x or self.model_rule[1])
            ),
            'stale_after': lambda x: self.on_monitor(lambda m: m.configure(stale_after_s=x)),
            'commands_timeout': lambda x: self.on_monitor(
                lambda m: m.configure(commands_timeout_s=x)
            ),
            'status_every_sample': lambda x: setattr(self, 'status_every_sample', x),
        }

    def configure(self) -> None:
        """Load the model (digest checked), build the monitor, subscribe."""
        surface = self.param('surface')
        task = self.param('monitor_name') or DETECTOR_DIAG[surface]
        self.status_name, hw = status_identity(self, task, surface)
        self.hardware_id = self.param('hardware_id') or hw
        self.also_publish_on = relative(DETECTOR_STATUS_TOPIC)  # the isolator's feed
        self.status_every_sample = self.param('status_every_sample')
        loaded = self.load_model(self.param('model') or surface)
        # the alarm rule: the parameters where set, else the one the model was calibrated to
        turbulence = self.param('turbulence')
        self.model_rule = loaded.alarm_rule(turbulence)
        shortfall = loaded.alarm_rule_shortfall(turbulence)
        if shortfall:
            self.get_logger().warning(f'{loaded.artifact_id}: {shortfall}')
        threshold = self.param('threshold') or self.model_rule[0]
        persistence = self.param('persistence') or self.model_rule[1]
        stale_after = self.param('stale_after')
        self.monitor = DetectorMonitor(
            loaded.posterior.p1,
            loaded.artifact_id,
            float(loaded.manifest['sample_rate_hz']),
            threshold,
            persistence,
            stale_after,
            self.param('commands_timeout'),
            self.param('latch'),
            window=int(loaded.manifest['filter']['window']),
        )
        # the paper's models read the filtered IMU, the residual ones the estimator's
        # innovations (self.input, a ModelInput)
        self.subscribe(Imu, relative(self.input.topic), self.imu_callback, SENSOR_SUBSCRIBER_QOS)
        # the controller's output: whether the loop the models learnt is still closed
        self.subscribe(
            JointState, relative(ACTUATOR_COMMAND_TOPIC), self.command_callback, COMMAND_QOS
        )
        f = loaded.manifest.get('filter', {})
        self.get_logger().info(
            f'{self.status_name}: model {loaded.artifact_id} (trained on a {f.get("kind")} mean '
            f'of the {loaded.feature_set} over {f.get("window")} samples at '
            f'{loaded.manifest["sample_rate_hz"]:g} Hz, read from {self.input.topic}), '
            f'threshold {threshold:g}, persistence {persistence} (turbulence {turbulence}), '
            f'stale after {stale_after:g} s'
        )

    def command_callback(self, msg: JointState) -> None:
        """An actuator command came: the loop is closed (its content is not read here)."""
        if self.monitor.commands_heard(self.now_s()):
            self.publish(self.now_s())

    def imu_callback(self, msg: Imu) -> None:
        """Classify one filtered sample (or innovation); publish at once if the level
        changed."""
        self.monitor.received(self.now_s())  # the stale rule runs on receipt times
        try:
            t, row = self.input.row(msg)
        except ValueError as exc:  # a frame it cannot convert: counted like a NaN sample
            self._warn_sample(f'sample rejected: {exc}')
            t = cv.from_stamp(msg.header.stamp)
            changed = self.monitor.reject(str(exc))
        else:
            changed = self.monitor.update(t, row)
        if changed or self.status_every_sample:
            self.publish(t)


def main(args: list[str] | None = None) -> int:
    """``ros2 run swift_fdi svm_detector --ros-args -p surface:=aileron``."""
    return spin_node(SvmDetector, args)


if __name__ == '__main__':
    raise SystemExit(main())
