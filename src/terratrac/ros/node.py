"""``terratrac node``: the live estimator on ROS 2, publishing the traction envelope as it drives.

The node subscribes to the robot's topics with the topic map of ``terratrac
estimate`` on bags (:mod:`terratrac.io.bag`), aligns them as the bag reader
does (:class:`~terratrac.ros.align.OnlineAligner`), folds each aligned sample
into the estimator that ``terratrac estimate`` would use for the same columns
(:func:`terratrac.estimation.make_estimator`: the four-wheel
:class:`~terratrac.estimation.fusion.DriveEstimator`, or the paper's one-wheel
:class:`~terratrac.estimation.sinkage.OnlineEstimator` for a one-wheel sinkage
map) and publishes, for every sample:

``~/estimate`` (``diagnostic_msgs/DiagnosticArray``)
    ``header.stamp`` the sample's stamp; one ``DiagnosticStatus`` named
    ``terratrac/soil`` with every column of ``terratrac estimate`` that is not
    a wheel's (``rci_kpa``, ``rci_kpa_lo``, ``rci_kpa_hi``, ``mobility_number``,
    ``mu_peak``, ``slip_peak``, ``max_traction_kn``, ``min_traction_kn``,
    ``valid``, ``reason``, ``model_mismatch``, ``route``, ...; and the
    sample's positions ``x_m``, ``y_m``, ``lat_deg``, ``lon_deg`` when the map
    has ``position`` or ``gps``, as ``estimate`` carries them) and one per
    wheel, ``terratrac/<joint>`` (or ``terratrac/<position>`` without a joint
    name), with that wheel's columns (``mu_peak_fl``, ``max_traction_kn_fl_lo``,
    ``valid_fl``, ...; a one-wheel map: the soil's peak and traction columns).
    Numbers are ``repr(float)`` (they read back exactly with ``float()``),
    flags ``True``/``False``. ``level`` is OK when the estimate is valid and
    not flagged, WARN while warming up, flagged (``model_mismatch``) or
    invalid with an estimate, ERROR when no estimate exists (NaN). With the
    net-traction route (an ``imu`` and the wheels' torques in the map) the
    soil's status ends with ``distance_since_peak_m``, the distance [m]
    driven (the integral of ``|body_speed_mps|`` over the samples' times)
    since a row last had ``peak_observed``, and ``probe_due``, whether that
    distance has reached ``probe_after_m`` (``--probe-after-m``, default
    :data:`PROBE_AFTER_M`): the peak is then an extrapolation and the
    robot's controller can schedule a slip probe (docs/ros2.md).
``~/wheel_torque_limit`` (``sensor_msgs/JointState``)
    The wheels' joint names and ``effort`` [N m] = r times each wheel's max
    traction (``max_traction_kn_<pos>``, one wheel: ``max_traction_kn``, in N),
    the largest driving torque that stays below the traction peak, capped by
    what the drive delivers at the wheel's speed
    (:func:`~terratrac.models.motor.limited_torque_scalar`: peak torque, power,
    top speed); NaN while no estimate exists.

Inputs are reliable and keep all (:func:`~terratrac.ros.graph.replay_qos`) on
topics whose publishers are all reliable when the node subscribes (a
``terratrac replay``: nothing lost, even at ``--rate 0``), else best effort with
a small history (:func:`~terratrac.ros.graph.sensor_qos`); ``input_qos``
chooses one for all. Outputs are reliable, with a small history or, when every
input is a replay's, keeping all (:func:`~terratrac.ros.graph.results_qos`).
A message without header stamp is stamped with the node clock's receive time,
which is ROS time with ``use_sim_time``. A clock jump backwards restarts the estimator
(:mod:`terratrac.ros.align`).

The per-sample work is pure Python and NumPy in :class:`LiveEstimator` (no
rclpy), which the tests compare with ``terratrac estimate`` on a bag of the
same messages; :func:`run_node` is the rclpy shell around it. Once warmed up,
before its first callback, the node freezes what the start-up made out of the
garbage collector's passes (:func:`freeze_start_up`).
"""

from __future__ import annotations

import gc
import json
import math
import statistics
import time
from array import array
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from terratrac.estimation import LogEstimator, make_estimator
from terratrac.estimation.front import LayeredRow
from terratrac.estimation.fusion import WHEEL_OUTPUTS, DriveEstimate, wheel_output_column
from terratrac.estimation.layout import POSITION_COLUMNS, Mounting, WheelLayout, log_layout
from terratrac.estimation.settings import EstimatorConfig
from terratrac.io.bag_align import DEFAULT_MAX_GAP_S
from terratrac.io.bag_positions import OdomOrigin
from terratrac.io.bag_topics import TopicSpec, parse_topic_map, wheel_joints
from terratrac.models.motor import limited_torque_scalar
from terratrac.ros.align import AlignedSample, OnlineAligner

if TYPE_CHECKING:  # pragma: no cover - typing only
    from terratrac.robot import Robot
    from terratrac.ros.costmap import CostmapPublisher, CostmapSettings
    from terratrac.ros.graph import RosSession

__all__ = [
    "ACK_WAIT_S",
    "IDLE_FLUSH_S",
    "LEVEL_ERROR",
    "LEVEL_OK",
    "LEVEL_WARN",
    "NODE_NAME",
    "PROBE_AFTER_M",
    "LiveEstimator",
    "NodeSettings",
    "NodeStats",
    "WheelStatus",
    "format_value",
    "format_values",
    "freeze_start_up",
    "plain_row",
    "run_node",
]

NODE_NAME = "terratrac"
"""The node's default name (``/terratrac/estimate``, ``/terratrac/wheel_torque_limit``)."""

LEVEL_OK, LEVEL_WARN, LEVEL_ERROR = 0, 1, 2
"""``diagnostic_msgs/DiagnosticStatus`` levels (OK, WARN, ERROR)."""

_PER_WHEEL_FLAGS = ("valid", "reason")

RCLPY_PARAMETERS = frozenset({"use_sim_time", "start_type_description_service"})
"""Parameters every rclpy node declares itself (``use_sim_time`` is honoured by its clock)."""

IDLE_FLUSH_S = 0.5
"""Wall time [s] without any message after which the held samples are emitted."""

PROBE_AFTER_M = 50.0
"""Distance [m] without an observed peak after which the soil's status says ``probe_due``."""

ACK_WAIT_S = 5.0
"""Longest wait [s], after ``max_samples``, for the subscribers to acknowledge the last outputs."""


def _ack_poll() -> Any:
    """One wait for acknowledgements (``rclpy.duration.Duration``, 50 ms): signals in between."""
    from rclpy.duration import Duration

    return Duration(nanoseconds=50_000_000)


def format_value(value: float | bool | str) -> str:
    """Write a column's value as a ``KeyValue`` string that reads back exactly.

    Parameters
    ----------
    value
        A float (``repr``: ``float(text) == value``, NaN as ``nan``), a flag
        (``True``/``False``) or a text (as is).

    Returns
    -------
    str
        The text.
    """
    if isinstance(value, bool | str):
        return str(value)
    return repr(float(value))


_FORMATS: dict[type, Callable[[Any], str]] = {float: repr, bool: str, str: str}
""":func:`format_value` of a value of each exact type (``repr(float(v))`` is ``repr(v)``)."""


def format_values(values: Iterable[float | bool | str]) -> list[str]:
    """Return :func:`format_value` of each value, in order (a row's values in one pass).

    A float, flag or text (exact types) takes its writer from :data:`_FORMATS`
    without the checks of :func:`format_value`; any other value (an int, a
    NumPy scalar) goes through :func:`format_value` itself.

    Parameters
    ----------
    values
        The values.

    Returns
    -------
    list of str
        Their texts.
    """
    formats = _FORMATS
    return [formats.get(v.__class__, format_value)(v) for v in values]


def plain_row(row: Mapping[str, float | bool | str]) -> dict[str, float | bool | str]:
    """Return an estimate row as a dict: a drive's streamed row read once, a dict as is.

    A :class:`~terratrac.estimation.fusion.DriveEstimate` (and the
    :class:`~terratrac.estimation.front.LayeredRow` over it, with the net-traction
    route) reads its columns lazily, each through its reader; its ``to_dict``
    reads every column once,
    after which the statuses, the torque limits and the costmap read a dict.

    Parameters
    ----------
    row
        From the estimator's ``update``.

    Returns
    -------
    dict
        Column -> value, in the row's column order.
    """
    if type(row) is dict:
        return row
    if isinstance(row, DriveEstimate | LayeredRow):
        return row.to_dict()
    return dict(row)


@dataclass(frozen=True)
class NodeSettings:
    """What the node runs with (the flags and ROS parameters of ``terratrac node``).

    Attributes
    ----------
    robot
        The robot (tire, radius, drive limits, mass for the loads).
    config
        Estimator settings.
    topic_map
        ``{input: "topic[:joint]"}`` (:mod:`terratrac.io.bag`).
    mounting
        How the sinkage sensors ride (the passes N of eq. 8).
    max_gap_s
        Longest gap [s] in a stream across which it is interpolated.
    sinkage_offset_m
        Range sinkage: the range [m] over undisturbed ground, or None (the
        range is the sinkage).
    use_receive_time
        Stamp every message with its receive time, ignoring header stamps.
    odom_origin
        Where the odometry frame sits on the map, for ``x_m``, ``y_m`` from an
        Odometry's pose (:mod:`terratrac.io.bag_positions`), or None.
    input_qos
        The inputs' QoS: ``"sensor"`` (best effort, depth 10:
        :func:`~terratrac.ros.graph.sensor_qos`), ``"replay"`` (reliable, keep
        all: :func:`~terratrac.ros.graph.replay_qos`, nothing lost from a
        ``terratrac replay``) or ``"auto"``: each topic ``replay`` when every
        publisher of it is reliable when the node subscribes, else ``sensor``.
    parameters
        The effective settings as ROS parameters (declared on the node, for
        ``ros2 param``).
    costmap
        The costmap and soil map (``~/costmap``, ``~/soil_map``:
        :mod:`terratrac.ros.costmap`), or None: not published.
    probe_after_m
        Distance [m] driven without an observed peak (the net-traction route's
        ``peak_observed``) after which the soil's status says ``probe_due``.
    """

    robot: Robot
    config: EstimatorConfig
    topic_map: Mapping[str, str]
    mounting: Mounting = field(default_factory=Mounting)
    max_gap_s: float = DEFAULT_MAX_GAP_S
    sinkage_offset_m: float | None = None
    use_receive_time: bool = False
    odom_origin: OdomOrigin | None = None
    input_qos: str = "auto"
    parameters: Mapping[str, str | float | bool] = field(default_factory=dict)
    costmap: CostmapSettings | None = None
    probe_after_m: float = PROBE_AFTER_M


@dataclass(frozen=True, slots=True)
class WheelStatus:
    """One ``DiagnosticStatus`` of ``~/estimate``, before it becomes a message.

    Attributes
    ----------
    name
        ``terratrac/soil`` or ``terratrac/<joint>``.
    level
        :data:`LEVEL_OK`, :data:`LEVEL_WARN` or :data:`LEVEL_ERROR`.
    message
        The estimate's reason (``ok``, ``warming_up``, ...).
    values
        ``(key, text)`` pairs (:func:`format_value`).
    """

    name: str
    level: int
    message: str
    values: tuple[tuple[str, str], ...]


@dataclass(frozen=True, slots=True)
class _WheelKeys:
    """A wheel's status: its name, its columns, and the columns its level reads.

    ``flags`` are its ``valid``, ``reason`` and ``mu_peak`` columns; None for
    the one-wheel map, whose wheel's level is the soil's.
    """

    name: str
    keys: tuple[str, ...]
    flags: tuple[str, str, str] | None

    @classmethod
    def of(cls, position: str | None, joint: str, keys: tuple[str, ...]) -> _WheelKeys:
        """Return the keys of the wheel at ``position`` (None: the one-wheel map's)."""
        flags = (
            None
            if position is None
            else (
                f"valid_{position}",
                f"reason_{position}",
                wheel_output_column("mu_peak", position),
            )
        )
        return cls(f"terratrac/{joint}", keys, flags)


def _level(valid: bool, mismatch: bool, reason: str, estimate: float) -> int:
    """OK when valid and not flagged; WARN warming up, flagged or with an estimate; else ERROR."""
    if valid and not mismatch:
        return LEVEL_OK
    if reason == "warming_up" or not math.isnan(estimate):
        return LEVEL_WARN
    return LEVEL_ERROR


class LiveEstimator:
    """The node's per-sample work: aligned samples in, estimate rows and torque limits out.

    Builds the estimator ``terratrac estimate`` uses for the aligned columns
    (:func:`~terratrac.estimation.make_estimator` of their
    :func:`~terratrac.estimation.layout.log_layout`) and feeds it one sample at a
    time with the streaming ``update``, the same steps as the batch that
    ``estimate`` runs (they agree to a few ulps of ``exp``).

    Parameters
    ----------
    settings
        Robot, estimator settings, topic map and alignment settings.
    msgtypes
        Topic -> message type for every mapped topic.

    Attributes
    ----------
    aligner
        The online alignment.
    columns
        The estimate's columns (those of ``terratrac estimate``).
    joints
        The wheels' joint names in ``~/wheel_torque_limit``, one per wheel of the layout.

    Raises
    ------
    InputError
        A map whose columns break the log contract, an unsupported message
        type, a motor current without the robot's torque constant.
    """

    def __init__(self, settings: NodeSettings, msgtypes: Mapping[str, str]) -> None:
        self.settings = settings
        specs = parse_topic_map(settings.topic_map, "topic map")
        self.aligner = OnlineAligner(
            specs,
            msgtypes,
            max_gap_s=settings.max_gap_s,
            sinkage_offset_m=settings.sinkage_offset_m,
            use_receive_time=settings.use_receive_time,
            odom_origin=settings.odom_origin,
        )
        self.layout = log_layout(self.aligner.columns, "topic map", mounting=settings.mounting)
        self._wheels: tuple[WheelLayout, ...] = tuple(self.layout.per_wheel)
        #: the statuses of a sample of NaN (from :meth:`warm_up`): the outputs' skeleton
        self.warm_statuses: list[WheelStatus] = []
        self._estimator = self._new_estimator()
        self.columns: tuple[str, ...] = self._estimator.columns
        self.joints = tuple(_joint_name(specs, w.position) for w in self._wheels)
        every_wheel = {k for p in ("fl", "fr", "rl", "rr") for k in self._wheel_keys(p)}
        # the statuses' keys are fixed by the layout: a sample only reads and formats values
        self._soil_keys = tuple(c for c in self.columns if c not in every_wheel)
        #: the sample's positions, carried into the soil's status as estimate carries them
        self._positions = tuple(c for c in POSITION_COLUMNS if c in self.aligner.columns)
        self._soil_status_keys = (*self._soil_keys, *self._positions)
        self._max_traction_names = tuple(
            wheel_output_column("max_traction_kn", w.position) if w.position else "max_traction_kn"
            for w in self._wheels
        )
        self._wheel_statuses = tuple(
            _WheelKeys.of(w.position, joint, self._wheel_keys(w.position))
            for w, joint in zip(self._wheels, self.joints, strict=True)
        )
        #: whether the estimate has the net-traction route (its ``peak_observed``)
        self.has_net_route = "peak_observed" in self.columns
        self._reset_distance()

    def _new_estimator(self) -> LogEstimator:
        return make_estimator(
            self.settings.robot, self.settings.config, self.layout, source="topic map"
        )

    def warm_up(self) -> None:
        """Compile the estimator's step now (numba), not in the first sample's callback."""
        nan = AlignedSample(0, 0.0, dict.fromkeys(self.aligner.columns[1:], math.nan))
        row = self.step(nan)
        self.torque_limits_nm(self.max_tractions_kn(row), nan)
        self.warm_statuses = self.statuses(row, nan)
        self.restart()

    def restart(self) -> None:
        """Start the estimator afresh (a clock jump backwards: a new run)."""
        self._estimator = self._new_estimator()
        self._reset_distance()

    def _reset_distance(self) -> None:
        #: distance [m] driven since a row last had ``peak_observed`` (or since the start)
        self.distance_since_peak_m = 0.0
        self._last_time_s = math.nan

    def _advance(self, sample: AlignedSample, peak_observed: bool) -> None:
        """Add the distance since the last sample, ``|V| dt`` (V unknown: none); 0 at a peak."""
        speed = abs(sample.values.get("body_speed_mps", math.nan))
        dt = sample.time_s - self._last_time_s
        if dt > 0.0 and math.isfinite(speed):
            self.distance_since_peak_m += speed * dt
        if math.isfinite(sample.time_s):
            self._last_time_s = sample.time_s
        if peak_observed:
            self.distance_since_peak_m = 0.0

    def step(self, sample: AlignedSample) -> dict[str, float | bool | str]:
        """Fold one aligned sample into the estimator and return its estimate row.

        Parameters
        ----------
        sample
            From :attr:`aligner`; a sample with ``restart`` set restarts first.

        Returns
        -------
        dict
            Column -> value, the row ``terratrac estimate`` writes for it (read
            once: :func:`plain_row`).
        """
        if sample.restart:
            self.restart()
        row = plain_row(self._estimator.update(sample.time_s, sample.values))
        if self.has_net_route:
            self._advance(sample, bool(row["peak_observed"]))
        return row

    def statuses(
        self, row: Mapping[str, float | bool | str], sample: AlignedSample
    ) -> list[WheelStatus]:
        """Return the ``DiagnosticStatus`` entries of one row: the soil, then each wheel.

        The soil's carries the positions of ``sample`` (the row's sample) after the row's
        columns, then, with the net-traction route, ``distance_since_peak_m`` and
        ``probe_due`` (as of the last :meth:`step`).
        """
        row = plain_row(row)
        reason = str(row["reason"])
        mismatch = bool(row["model_mismatch"])
        values = [
            *map(row.__getitem__, self._soil_keys),
            *map(sample.values.__getitem__, self._positions),
        ]
        soil = WheelStatus(
            "terratrac/soil",
            _level(bool(row["valid"]), mismatch, reason, float(row["rci_kpa"])),
            reason,
            (
                *zip(self._soil_status_keys, format_values(values), strict=True),
                *self._probe_values(),
            ),
        )
        out = [soil]
        for wheel in self._wheel_statuses:
            if wheel.flags is None:  # one wheel: the soil's flags
                valid, wreason, estimate = bool(row["valid"]), reason, float(row["mu_peak"])
            else:
                valid_key, reason_key, estimate_key = wheel.flags
                valid, wreason = bool(row[valid_key]), str(row[reason_key])
                estimate = float(row[estimate_key])
            texts = format_values(map(row.__getitem__, wheel.keys))
            out.append(
                WheelStatus(
                    wheel.name,
                    _level(valid, mismatch, wreason, estimate),
                    wreason,
                    tuple(zip(wheel.keys, texts, strict=True)),
                )
            )
        return out

    def _probe_values(self) -> tuple[tuple[str, str], ...]:
        """``distance_since_peak_m`` and ``probe_due`` (none without the net-traction route)."""
        if not self.has_net_route:
            return ()
        distance = self.distance_since_peak_m
        due = distance >= self.settings.probe_after_m
        return (("distance_since_peak_m", format_value(distance)), ("probe_due", format_value(due)))

    def _wheel_keys(self, position: str | None) -> tuple[str, ...]:
        if position is None:
            return tuple(q for q in WHEEL_OUTPUTS if q in self.columns)
        return (
            *(wheel_output_column(q, position) for q in WHEEL_OUTPUTS),
            *(f"{flag}_{position}" for flag in _PER_WHEEL_FLAGS),
        )

    def max_tractions_kn(self, row: Mapping[str, float | bool | str]) -> list[float]:
        """Return each wheel's max traction [kN] in a row (``max_traction_kn_<pos>``)."""
        return [float(row[name]) for name in self._max_traction_names]

    def torque_limits_nm(
        self, max_traction_kn: Sequence[float], sample: AlignedSample
    ) -> list[float]:
        """Each wheel's torque limit [N m]: r times its max traction, capped by the drive.

        ``T = r F_max`` with ``F_max`` the wheel's net traction peak (eq. 5
        and 17). Brixius' gross traction is ``T / r`` and the net traction is
        the gross minus the motion resistance, so the torque at the peak is
        ``r (F_max + MR W)``: this limit sits below it by the motion
        resistance's torque, on the safe side. It is capped by what the drive
        delivers at the wheel's speed (peak torque, power limit, fading below
        the top speed: :func:`~terratrac.models.motor.limited_torque_scalar`;
        an unknown speed caps at the peak torque).

        Parameters
        ----------
        max_traction_kn
            Each wheel's max traction [kN], in the order of :attr:`joints`
            (:meth:`max_tractions_kn`).
        sample
            The sample (its wheel speeds, for the drive's power and speed limits).

        Returns
        -------
        list of float
            In the order of :attr:`joints`; NaN where no estimate exists.
        """
        robot = self.settings.robot
        out = []
        for wheel, traction_kn in zip(self._wheels, max_traction_kn, strict=True):
            command_nm = robot.radius_m * traction_kn * 1000.0  # r F [kN -> N]
            speed_column = wheel.column("wheel_speed_radps")
            speed = math.nan if speed_column is None else sample.values[speed_column]
            if math.isnan(command_nm):
                out.append(math.nan)
                continue
            out.append(
                limited_torque_scalar(
                    command_nm,
                    speed,
                    robot.max_wheel_torque_nm,
                    robot.max_wheel_power_w,
                    robot.max_wheel_speed_radps,
                )[0]
            )
        return out


def _joint_name(specs: Mapping[str, TopicSpec], position: str | None) -> str:
    """Return a wheel's joint (from ``wheels`` or its own JointState key), else its position."""
    suffix = "" if position is None else f"_{position}"
    wheels = specs.get("wheels")
    if wheels is not None and position is not None:
        joint = wheel_joints(wheels.joint).get(position)
        if joint:
            return joint
    for key in (f"wheel_speed{suffix}", f"torque{suffix}"):
        spec = specs.get(key)
        if spec is not None and spec.joint:
            return spec.joint
    return position or "wheel"


# -- the rclpy shell -----------------------------------------------------------------------


@dataclass
class NodeStats:
    """What the node measured: per-sample time in the callback, its own work and the middleware's.

    Attributes
    ----------
    samples
        Samples published.
    processing_s
        Per sample [s]: the callback's own work (alignment, estimator, filling
        both messages) of each message that completed samples, divided by the
        samples it completed (the newest :data:`KEEP` kept: at most 3.2 MB).
    publish_s
        Per sample [s]: the two ``publish`` calls (serialisation and the DDS
        write to every matched reader, the middleware's share).
    restarts, late_samples
        From the aligner.
    costmap_s
        With a costmap: ``{"tick": [s, ...], "compute": [s, ...]}``, the timer's own
        work per tick and the worker's per window (the newest :data:`KEEP`).
    """

    samples: int = 0
    processing_s: array[float] = field(default_factory=lambda: array("d"))
    publish_s: array[float] = field(default_factory=lambda: array("d"))
    restarts: int = 0
    late_samples: int = 0
    costmap_s: dict[str, array[float]] | None = None

    KEEP = 100_000

    def record(self, seconds: float, publish_seconds: float, samples: int) -> None:
        """Note one callback: ``samples`` samples in ``seconds``, of which publishing took some."""
        self.samples += samples
        self.processing_s.extend([(seconds - publish_seconds) / samples] * samples)
        self.publish_s.extend([publish_seconds / samples] * samples)
        for times in (self.processing_s, self.publish_s):
            if len(times) > 2 * self.KEEP:
                del times[: -self.KEEP]

    def record_costmap(self, what: str, seconds: float) -> None:
        """Note one costmap tick or window computation (``what``: ``tick``, ``compute``)."""
        if self.costmap_s is None:
            self.costmap_s = {"tick": array("d"), "compute": array("d")}
        times = self.costmap_s[what]
        times.append(seconds)
        if len(times) > 2 * self.KEEP:
            del times[: -self.KEEP]

    def to_dict(self) -> dict[str, float | int | None]:
        """Return the median and 99th percentile [ms] of each time, and the counts.

        ``processing`` (the node's own work), ``publish`` (the middleware's) and
        ``callback`` (both); with a costmap also ``costmap_tick`` and
        ``costmap_compute`` (:attr:`costmap_s`).
        """
        callback = [p + q for p, q in zip(self.processing_s, self.publish_s, strict=True)]
        out: dict[str, float | int | None] = {"samples": self.samples}
        timed: list[tuple[str, Sequence[float]]] = [
            ("processing", self.processing_s),
            ("publish", self.publish_s),
            ("callback", callback),
        ]
        if self.costmap_s is not None:
            timed += [(f"costmap_{k}", v) for k, v in self.costmap_s.items()]
        for name, values in timed:
            times = sorted(values)
            p99 = times[max(0, math.ceil(0.99 * len(times)) - 1)] if times else None
            out[f"{name}_ms_median"] = statistics.median(times) * 1e3 if times else None
            out[f"{name}_ms_p99"] = None if p99 is None else p99 * 1e3
        out["restarts"] = self.restarts
        out["late_samples"] = self.late_samples
        return out


def freeze_start_up() -> int:
    """Keep the objects made so far out of the garbage collector's passes; return how many.

    After the start-up (numba's compiled step, the middleware's message types,
    the estimator: ~135,000 objects) a full pass of the collector visits them
    all, ~0.1 s in the middle of some callback; frozen (:func:`gc.freeze`, after
    one last collection, so that no garbage is kept) the passes visit only the
    objects made since. Nothing the node computes changes.

    Returns
    -------
    int
        The objects frozen in all (:func:`gc.get_freeze_count`).
    """
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()


def _discover_types(
    session: RosSession, node: Any, topics: Sequence[str], log: Callable[[str], None]
) -> dict[str, str]:
    """Wait until every topic is advertised and return its message type (rosbags spelling)."""
    found: dict[str, str] = {}
    said = 0.0

    def done() -> bool:
        nonlocal said
        for name, types in node.get_topic_names_and_types():
            if name in topics and name not in found and types:
                found[name] = str(types[0])
        missing = [t for t in topics if t not in found]
        if missing and time.monotonic() - said > 5.0:
            log(f"waiting for {', '.join(missing)}")
            said = time.monotonic()
        return not missing

    session.spin_until(done, period_s=0.1)
    return found


def _start_costmap(
    node: Any, settings: NodeSettings, msgtypes: Mapping[str, str], stats: NodeStats
) -> CostmapPublisher:
    """Start ``~/costmap`` and ``~/soil_map`` (:mod:`terratrac.ros.costmap`)."""
    from terratrac.ros.costmap import CostmapPublisher, LiveCostmap

    assert settings.costmap is not None
    computation = LiveCostmap(settings.costmap, settings.robot)
    pose_type = msgtypes[settings.costmap.pose_topic]
    return CostmapPublisher(node, computation, pose_type, stats.record_costmap)


def run_node(
    session: RosSession,
    settings_from: Callable[[Mapping[str, object]], NodeSettings],
    *,
    name: str = NODE_NAME,
    stats_path: Path | None = None,
    max_samples: int | None = None,
    idle_flush_s: float = IDLE_FLUSH_S,
    log: Callable[[str], None] | None = None,
) -> NodeStats:
    """Run the node in a ROS session until a stop signal (or ``max_samples``).

    Parameters
    ----------
    session
        The running session (:func:`terratrac.ros.graph.ros_session`).
    settings_from
        ROS parameters given to the node (``--ros-args -p``, a params file)
        -> its settings; raises :class:`~terratrac.errors.InputError` on a bad one.
    name
        Node name.
    stats_path
        Write :meth:`NodeStats.to_dict` there as JSON on exit (also on a signal).
    max_samples
        Stop after this many samples (None: run until a signal).
    idle_flush_s
        Emit the held samples once no message came for this long [s] of wall
        time (the input stopped: a bag's end, a dead sensor bus).
    log
        Where progress lines go (default: the node's logger).

    Returns
    -------
    NodeStats
        The measurements.

    Raises
    ------
    terratrac.ros.graph.Interrupted
        On SIGINT or SIGTERM (after writing the stats).
    InputError
        Bad settings, or a topic whose type does not fit its input.
    """
    from terratrac.ros.graph import (
        input_qos_name,
        message_class,
        replay_qos,
        results_qos,
        sensor_qos,
    )

    node = session.node(name, automatically_declare_parameters_from_overrides=True)
    given = {
        p.name: p.value
        for p in node.get_parameters_by_prefix("").values()
        if p.name not in RCLPY_PARAMETERS and not p.name.startswith("qos_overrides.")
    }
    settings = settings_from(given)
    for key, value in settings.parameters.items():
        if not node.has_parameter(key):
            node.declare_parameter(key, value)

    def info(text: str) -> None:
        node.get_logger().info(text)

    say = log or info
    stats = NodeStats()
    live: LiveEstimator | None = None
    costmap: CostmapPublisher | None = None
    specs = parse_topic_map(settings.topic_map, "topic map")
    topics = list(dict.fromkeys(spec.topic for spec in specs.values()))
    if settings.costmap is not None:
        topics = list(dict.fromkeys([*topics, settings.costmap.pose_topic]))
    try:
        msgtypes = _discover_types(session, node, topics, say)
        live = LiveEstimator(settings, msgtypes)
        live.warm_up()
        if settings.costmap is not None:
            costmap = _start_costmap(node, settings, msgtypes, stats)
        diag = message_class("diagnostic_msgs/msg/DiagnosticArray")
        status_cls = message_class("diagnostic_msgs/msg/DiagnosticStatus")
        key_value = message_class("diagnostic_msgs/msg/KeyValue")
        joint_state = message_class("sensor_msgs/msg/JointState")
        time_cls = message_class("builtin_interfaces/msg/Time")
        qos_names = {t: input_qos_name(node, t, settings.input_qos) for t in live.aligner.topics}
        outputs_qos = results_qos(qos_names.values())
        estimate_pub: Any = node.create_publisher(diag, "~/estimate", outputs_qos)
        limit_pub: Any = node.create_publisher(joint_state, "~/wheel_torque_limit", outputs_qos)
        clock = node.get_clock()
        last_message = [time.perf_counter()]

        # one message of each kind, filled in place: the statuses and their keys are fixed
        # by the layout, so a sample only sets its stamp, levels, reasons and value texts
        out = diag()
        out.status = [
            status_cls(
                name=s.name,
                hardware_id=name,
                values=[key_value(key=k, value="") for k, _ in s.values],
            )
            for s in live.warm_statuses
        ]
        levels = {level: bytes([level]) for level in (LEVEL_OK, LEVEL_WARN, LEVEL_ERROR)}
        limit = joint_state()
        limit.name = list(live.joints)

        def publish(sample: AlignedSample) -> float:
            """Publish a sample's outputs; return the time [s] the publish calls took."""
            row = live.step(sample)
            if costmap is not None:
                costmap.add(row)
            sec, nanosec = divmod(sample.stamp_ns, 1_000_000_000)
            stamp = time_cls(sec=sec, nanosec=nanosec)
            out.header.stamp = stamp
            for status_msg, status in zip(out.status, live.statuses(row, sample), strict=True):
                status_msg.level = levels[status.level]
                status_msg.message = status.message
                for pair, (_, text) in zip(status_msg.values, status.values, strict=True):
                    pair.value = text
            limit.header.stamp = stamp
            limit.effort = live.torque_limits_nm(live.max_tractions_kn(row), sample)
            start = time.perf_counter()
            estimate_pub.publish(out)
            limit_pub.publish(limit)
            return time.perf_counter() - start

        def callback_for(topic: str) -> Callable[[Any], None]:
            aligner = live.aligner

            def callback(msg: Any) -> None:
                start = last_message[0] = time.perf_counter()
                samples = aligner.add(topic, msg, clock.now().nanoseconds)
                if samples:
                    publishing = sum(publish(sample) for sample in samples)
                    stats.record(time.perf_counter() - start, publishing, len(samples))

            return callback

        freeze_start_up()
        for topic in live.aligner.topics:
            qos = replay_qos() if qos_names[topic] == "replay" else sensor_qos()
            node.create_subscription(
                message_class(msgtypes[topic]), topic, callback_for(topic), qos
            )

        def flush_when_idle() -> None:
            # the input stopped (end of a replay): what is held is what a bag's end gives
            if live.aligner.held and time.perf_counter() - last_message[0] > idle_flush_s:
                for sample in live.aligner.flush():
                    publish(sample)
                    stats.samples += 1

        node.create_timer(min(0.1, idle_flush_s / 2), flush_when_idle)
        topics_text = ", ".join(f"{t} ({qos_names[t]})" for t in live.aligner.topics)
        say(f"estimating from {topics_text} (timeline {live.aligner.timeline_topic})")
        session.spin_until(
            lambda: max_samples is not None and stats.samples >= max_samples, period_s=0.05
        )
        # done (--max-samples): the last outputs reach the subscribers before the node goes
        deadline = time.monotonic() + ACK_WAIT_S
        for publisher in (estimate_pub, limit_pub):
            while not publisher.wait_for_all_acked(_ack_poll()) and time.monotonic() < deadline:
                session.check()
    finally:
        if costmap is not None:
            costmap.close()
        if live is not None:
            stats.restarts = live.aligner.restarts
            stats.late_samples = live.aligner.late_samples
        if stats_path is not None:
            stats_path.write_text(json.dumps(stats.to_dict(), indent=2) + "\n")
    return stats
