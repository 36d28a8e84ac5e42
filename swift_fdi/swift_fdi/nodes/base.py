"""The shell every monitor node shares: a managed (lifecycle) node publishing one monitor's
status on ``/diagnostics``, at once when the level changes (the node calls
:meth:`MonitorNode.publish`) and every ``status_period_s`` in any case, with the monitor's
stale check on a timer (the ros2/diagnostics updater's rule, docs/design.md "Diagnostics").

Lifecycle (rclpy's ``LifecycleNode``, driven through the standard ``~/change_state``
services): *configure* reads the parameters, loads and checks the models and subscribes;
*activate* starts classifying and publishing; *deactivate* stops both (samples are dropped
and counted nowhere: the monitor sees no input and says so when reactivated); *cleanup*
drops the monitor and its subscriptions; *shutdown* the same. With ``autostart`` (the
default, so a plain ``ros2 launch`` or ``swift-launch`` brings the graph up) the node
configures and activates itself at start, and a configuration that fails ends the node in
one line, as before; without it a lifecycle manager drives it.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from std_srvs.srv import Trigger
from swift_msgs_py.in_process import Handle, InProcessBus, publisher, subscription
from swift_msgs_py.levels import HEARTBEAT_S
from swift_msgs_py.names import (
    DIAGNOSTICS_TOPIC,
    IMU_FILTERED_TOPIC,
    INNOVATION_TOPIC,
    RESET_SERVICE,
)
from swift_msgs_py.node import ThrottledLog
from swift_msgs_py.params import Param, Value, declare_params, on_set_params
from swift_msgs_py.qos import DIAGNOSTICS_QOS

from swift_fdi.core.hysteresis import LATCH
from swift_fdi.core.monitor import STALE_AFTER_S
from swift_fdi.core.posterior import (
    SHIPPED_MODEL_DIR,
    SHIPPED_MODEL_DIRS,
    LoadedPosterior,
    load_posterior,
)
from swift_fdi.core.status import Status, status_due
from swift_fdi.core.stream_filter import InnovationFilter
from swift_msgs_py import conversions as cv

#: How often (node time, s) the timer checks for a stale input and a periodic status due.
CHECK_PERIOD_S = 0.1
#: The parameters every monitor node has (its own tables add them).
STATUS_PERIOD = Param(
    'status_period_s',
    HEARTBEAT_S,
    'seconds between periodic statuses (a level change is published at once)',
    read_only=False,
    minimum=0.0,
    exclusive_minimum=True,
)
MODEL_DIR = Param(
    'model_dir',
    '',
    'folder of the models and manifest.json; empty = the shipped models',
    at_configure=True,
)
#: The SVM nodes': which models, and so which input.
FEATURES = Param(
    'features',
    'imu',
    "what the SVM classifies: imu (the filtered IMU, the paper's models) or innovation (the "
    "effectiveness estimator's normalised innovations, the residual models: the estimator "
    'must run); with model_dir empty, the shipped models of that kind',
    choices=tuple(SHIPPED_MODEL_DIRS),
    at_configure=True,
)
STALE_AFTER = Param(
    'stale_after',
    STALE_AFTER_S,
    'seconds without a sample before the status says STALE',
    read_only=False,
    minimum=0.0,
    exclusive_minimum=True,
)
AUTOSTART = Param(
    'autostart',
    True,
    'configure and activate at start (false: wait for a lifecycle manager)',
)
LATCH_PARAM = Param(
    'latch',
    LATCH,
    'hold a confirmed fault in ERROR until ~/reset (false: it clears when the evidence does)',
    at_configure=True,
)


class ModelInput:
    """What a model's node reads, by the feature set its manifest names: the paper's models
    the filtered IMU (``/swift/imu/filtered``, as it comes); the residual models the
    effectiveness estimator's innovations (``/swift/fdi/innovation``), normalised and filtered
    here (:class:`~swift_fdi.core.stream_filter.InnovationFilter`, over the model's window)."""

    def __init__(self, loaded: LoadedPosterior) -> None:
        self.feature_set = loaded.feature_set
        self.filter: InnovationFilter | None = None
        self.topic = IMU_FILTERED_TOPIC
        if self.feature_set == 'innovation':
            self.topic = INNOVATION_TOPIC
            self.filter = InnovationFilter(
                int(loaded.manifest['filter']['window']),
                sample_rate_hz=float(loaded.manifest['sample_rate_hz']),
            )

    def row(self, msg) -> tuple[float, np.ndarray]:
        """(stamp s, the model's feature row) from one message; ValueError saying why a
        message cannot be used (its frame; for an innovation also its values or stamp)."""
        if self.filter is None:
            return cv.imu_to_array(msg)
        t, nu, var = cv.innovation_to_arrays(msg)
        return t, self.filter.update(t, nu, var)


#: How long (sim s, by the samples' own stamps) a sample waits for the demand it was measured
#: under before it goes on without it. The demand comes on its own topic and may trail the
#: sample under load (in the SIL at 10x real time 0.2 s is 20 ms of wall time).
PAIR_WAIT_S = 0.2
#: Demands kept to pair samples with (1 s at 50 Hz).
DEMAND_HISTORY = 50


class DemandHistory:
    """The surface demands a node has received (``/swift/actuators/demand``), the latest
    ``maxlen``: a malformed one is ignored and logged, time going back (a new flight) starts
    the history again."""

    def __init__(self, maxlen: int = DEMAND_HISTORY) -> None:
        self.items: deque[tuple[float, np.ndarray]] = deque(maxlen=maxlen)

    @property
    def newest_s(self) -> float:
        """The stamp of the newest demand (-inf before the first)."""
        return self.items[-1][0] if self.items else -np.inf

    def take(self, msg, warn: Callable[[str], object]) -> bool:
        """Keep the demand of a JointState; False (and ``warn(why)``, a
        :class:`~swift_msgs_py.node.ThrottledLog`) if malformed."""
        try:
            t, demand = cv.joint_state_to_array(msg)
        except ValueError as exc:
            warn(f'demand ignored: {exc}')
            return False
        if self.items and t < self.items[-1][0]:
            self.items.clear()  # time went back: a new flight
        self.items.append((t, demand))
        return True


class DemandPairing:
    """Samples waiting for the demand they were measured under: the one rule both nodes that
    compare the aircraft with its demands (the estimator, the control-response monitor) pair
    by. A sample is ready once a demand stamped at or after it has come (the demand in force
    is then known, as the replay knows it from the whole bag), once a sample ``wait_s``
    newer has come (its demand is not coming: the node goes on without it and says so), or
    when time went back behind it (a new flight: its demands are gone)."""

    def __init__(self, demands: DemandHistory, wait_s: float = PAIR_WAIT_S) -> None:
        self.demands = demands
        self.wait_s = float(wait_s)
        self.pending: deque[tuple[float, np.ndarray]] = deque()

    def push(self, t_s: float, row: np.ndarray) -> None:
        """A sample to pair (stamp s, its row)."""
        self.pending.append((t_s, row))

    def ready(self) -> Iterator[tuple[float, np.ndarray]]:
        """Take the waiting samples that are ready, oldest first."""
        while self.pending:
            t, row = self.pending[0]
            last = self.pending[-1][0]
            waiting = self.demands.newest_s < t - cv.SAME_STAMP_S
            if waiting and t <= last <= t + self.wait_s:
                return  # its demand may still come
            self.pending.popleft()
            yield t, row


class MonitorNode(LifecycleNode):
    """A managed node publishing one monitor's status. Subclasses pass their parameter
    table, implement :meth:`configure` (set ``monitor``, ``status_name``, ``hardware_id``;
    subscribe with :meth:`subscribe`) and may give :meth:`appliers` for the parameters that
    change at run time."""

    monitor: Any = None
    status_name: str = ''
    hardware_id: str = ''

    def __init__(
        self, name: str, params: Sequence[Param], bus: InProcessBus | None = None, **node_kwargs
    ) -> None:
        """``bus``: the composed process's local topics (None: every topic over DDS);
        ``node_kwargs`` go to rclpy's Node (the container passes each node its own
        arguments)."""
        super().__init__(name, **node_kwargs)
        self.bus = bus
        #: a per-sample warning (a sample or a demand it cannot use), at most once a second
        self._warn_sample = ThrottledLog(self.get_logger().warning)
        self._warn_demand = ThrottledLog(self.get_logger().warning)
        self.params_table = tuple(params)
        self.active = False
        declare_params(self, self.params_table)
        on_set_params(self, self.params_table, self.appliers(), lambda: not self.active)
        self.configure_error = ''
        self.last_published_s = -1e9
        self._subscriptions_made: list = []
        self._timer = None
        self._status_pub = None
        #: a second topic the status also goes to (the detectors: the isolator's feed)
        self.also_publish_on: str | None = None
        self._also_pub = None
        self.create_service(Trigger, RESET_SERVICE, self.reset_callback)
        if self.param('autostart'):
            if self.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                raise ValueError(self.configure_error or f'{name}: configuration failed')
            self.trigger_activate()

    # -- what a subclass provides ---------------------------------------------------------
    def configure(self) -> None:
        """Load what the monitor needs and subscribe; ValueError or OSError if it cannot."""
        raise NotImplementedError

    def appliers(self) -> dict[str, Callable[[Value], None]]:
        """Run-time changes of parameters: name -> function applying the new value."""
        return {'status_period_s': lambda x: setattr(self, 'status_period_s', float(x))}

    # -- helpers ---------------------------------------------------------------------------
    def param(self, name: str) -> Value:
        """A parameter's current value (a float one as float)."""
        value = self.get_parameter(name).value
        spec = next(p for p in self.params_table if p.name == name)
        return float(value) if isinstance(spec.default, float) else value

    def model_dir(self) -> str:
        """The ``model_dir`` parameter, the shipped models when it is empty (those of the
        ``features`` parameter's kind, on a node that has one)."""
        if self.param('model_dir'):
            return self.param('model_dir')
        if any(p.name == 'features' for p in self.params_table):
            return str(SHIPPED_MODEL_DIRS[self.param('features')])
        return str(SHIPPED_MODEL_DIR)

    def load_model(self, name: str) -> LoadedPosterior:
        """Model ``name`` of :meth:`model_dir` (digest checked), and its input; ValueError
        when it classifies other features than the ``features`` parameter says."""
        loaded = load_posterior(self.model_dir(), name)
        want = self.param('features')
        if loaded.feature_set != want:
            raise ValueError(
                f'{self.model_dir()}: its models classify {loaded.feature_set}, but this node '
                f'has features:={want} (set features:={loaded.feature_set}, or another '
                'model_dir)'
            )
        self.input = ModelInput(loaded)
        return loaded

    def on_monitor(self, apply: Callable[[Any], None]) -> None:
        """Apply a change to the monitor if it exists (configured); the parameter keeps the
        new value for the next configuration either way."""
        if self.monitor is not None:
            apply(self.monitor)

    def subscribe(self, msg_type, topic: str, callback: Callable, qos) -> None:
        """A subscription that hands messages on only while the node is active (in a composed
        process, through its bus)."""

        def gated(msg) -> None:
            if self.active:
                callback(msg)

        self._subscriptions_made.append(subscription(self, self.bus, msg_type, topic, gated, qos))

    def now_s(self) -> float:
        """The node's time (sim time under ``use_sim_time``), s."""
        return self.get_clock().now().nanoseconds * 1e-9

    # -- lifecycle ---------------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.status_period_s = self.param('status_period_s')
        try:
            self.configure()
        except (ValueError, OSError) as exc:
            self.configure_error = str(exc)
            self.get_logger().error(f'configuration failed: {exc}')
            self._release()
            return TransitionCallbackReturn.FAILURE
        self._status_pub = self.create_publisher(
            DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS
        )
        if self.also_publish_on:  # in a composed process the isolator may be local
            self._also_pub = publisher(
                self, self.bus, DiagnosticArray, self.also_publish_on, DIAGNOSTICS_QOS
            )
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = True
        self._timer = self.create_timer(CHECK_PERIOD_S, self.timer_callback)
        self.publish(self.now_s())
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        if self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = None
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.on_deactivate(state)
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def _release(self) -> None:
        for sub in self._subscriptions_made:
            if isinstance(sub, Handle):
                self.bus.unsubscribe(sub)
            else:
                self.destroy_subscription(sub)
        self._subscriptions_made.clear()
        for pub in (self._status_pub, self._also_pub):
            if pub is not None:
                self.destroy_publisher(getattr(pub, 'publisher', pub))
        self._status_pub = self._also_pub = None
        self.monitor = None

    def reset_callback(self, request: Trigger.Request, response: Trigger.Response):
        """``~/reset``: release the monitor's latched alarm (std_srvs/Trigger); refused
        while the node is not active. The new status is published at once."""
        if not self.active or self.monitor is None:
            response.success, response.message = False, 'not active: nothing to reset'
            return response
        changed, what = self.monitor.reset_alarm()
        self.get_logger().info(f'reset: {what}')
        if changed:
            self.publish(self.now_s())
        response.success, response.message = True, what
        return response

    # -- status ------------------------------------------------------------------------------
    def timer_callback(self) -> None:
        """The stale check, and the periodic status."""
        now = self.now_s()
        check = getattr(self.monitor, 'check_stale', None)
        went_stale = check(now) if check is not None else False
        if went_stale or status_due(now, self.last_published_s, self.status_period_s):
            self.publish(now)

    def publish(self, t_s: float) -> None:
        """The monitor's status, stamped ``t_s``, as a one-status DiagnosticArray (only while
        active)."""
        if not self.active or self._status_pub is None or self.monitor is None:
            return
        s: Status = self.monitor.status()
        msg = cv.status_array(
            t_s, self.status_name, self.hardware_id, s.level, s.message, s.values
        )
        self._status_pub.publish(msg)
        if self._also_pub is not None:
            self._also_pub.publish(msg)
        self.last_published_s = t_s
