"""The ``svm_detector`` node: one actuator's SVM fault detector on the filtered IMU stream.

One executable, one instance per surface (parameter ``surface``: elevator or aileron), each
loading its model (joblib, checked against the manifest's sha256) and publishing the
DiagnosticStatus of docs/design.md on ``/diagnostics``: immediately when the level changes, and
every ``status_period_s`` in any case. The decision logic is
:class:`swift_fdi.core.monitor.DetectorMonitor`.
"""

from __future__ import annotations

from functools import partial

from sensor_msgs.msg import Imu
from swift_msgs_py.names import DETECTOR_DIAG, HARDWARE_IDS, IMU_FILTERED_TOPIC
from swift_msgs_py.node import declare, relative, spin_node
from swift_msgs_py.qos import SENSOR_SUBSCRIBER_QOS

from swift_fdi.core.monitor import PERSISTENCE, STALE_AFTER_S, THRESHOLD, DetectorMonitor
from swift_fdi.core.posterior import SHIPPED_MODEL_DIR, load_posterior
from swift_fdi.nodes.base import MonitorNode
from swift_msgs_py import conversions as cv


class SvmDetector(MonitorNode):
    """Classifies every filtered sample; publishes the detector's status."""

    def __init__(self) -> None:
        super().__init__('svm_detector')
        p = partial(declare, self)
        surface = p('surface', 'elevator')
        if surface not in DETECTOR_DIAG:
            raise ValueError(f'surface must be one of {list(DETECTOR_DIAG)}, got {surface!r}')
        model_dir = p('model_dir', '') or str(SHIPPED_MODEL_DIR)
        model_name = p('model', surface)
        self.status_name = p('monitor_name', DETECTOR_DIAG[surface])
        self.hardware_id = p('hardware_id', HARDWARE_IDS[surface])
        threshold = p('threshold', THRESHOLD)
        persistence = p('persistence', PERSISTENCE)
        stale_after = p('stale_after', STALE_AFTER_S)
        # a status for every sample (stamped with the sample's time): for latency benchmarks
        # and debugging, not for flight (it is /diagnostics traffic at the IMU rate)
        self.status_every_sample = p('status_every_sample', False)
        loaded = load_posterior(model_dir, model_name)
        self.monitor = DetectorMonitor(
            loaded.posterior.p1,
            loaded.artifact_id,
            float(loaded.manifest['sample_rate_hz']),
            threshold,
            persistence,
            stale_after,
        )
        self.start_status()
        self.create_subscription(
            Imu, relative(IMU_FILTERED_TOPIC), self.imu_callback, SENSOR_SUBSCRIBER_QOS
        )
        f = loaded.manifest.get('filter', {})
        self.get_logger().info(
            f'{self.status_name}: model {loaded.artifact_id} (trained on a {f.get("kind")} mean '
            f'over {f.get("window")} samples at {loaded.manifest["sample_rate_hz"]:g} Hz), '
            f'threshold {threshold:g}, persistence {persistence}, stale after {stale_after:g} s'
        )

    def imu_callback(self, msg: Imu) -> None:
        """Classify one filtered sample; publish at once if the level changed."""
        try:
            t, row = cv.imu_to_array(msg)
        except ValueError as exc:  # a frame it cannot convert: counted like a NaN sample
            self.get_logger().warning(f'sample rejected: {exc}', throttle_duration_sec=1.0)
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
