"""The front door of estimation: the estimator a log needs, from robot, settings and layout.

:func:`make_estimator` decides once what ``terratrac estimate`` (on a file or a
bag), ``terratrac node`` (live) and the reproduction's suites all need:

* which estimator: the paper's one-wheel sinkage route
  (:class:`~terratrac.estimation.sinkage.OnlineEstimator`) for a one-wheel log
  with a sinkage and no torque, else the fusion of every wheel's routes
  (:class:`~terratrac.estimation.fusion.DriveEstimator`: four wheels, or one
  wheel with a torque), each wheel feeding the routes its columns allow and its
  sinkage route counting the passes of :class:`~terratrac.estimation.layout.Mounting`;
* the wheel torque from a motor current where the log has no torque
  (:meth:`~terratrac.robot.Robot.wheel_torque_nm`: the torque constant and the gear
  ratio), refusing a log whose robot cannot convert it;
* each wheel's readings by quantity from the log's columns;
* the net-traction route (:class:`~terratrac.estimation.net_route.NetRoute`, the
  body's force balance) beside the fusion, where the log has the forward
  accelerometer, the body speed and every wheel's torque (and ``net.enabled``):
  its columns (:data:`~terratrac.estimation.net_route.NET_COLUMNS`) follow the
  fusion's, and the fused peak takes it in (:func:`~terratrac.estimation.net_route.fuse_net`).

The :class:`LogEstimator` it returns has one face for both uses: :meth:`~LogEstimator.update`
folds one sample (the log's columns by name, as an aligned ROS sample gives them)
and :meth:`~LogEstimator.update_many` a chunk (the columns as arrays), the same
steps either way.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from operator import itemgetter
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from terratrac.errors import InputError
from terratrac.estimation import log_step
from terratrac.estimation.fusion import (
    FIELD_MODES,
    INPUT_FIELDS,
    DriveEstimate,
    DriveEstimator,
    WheelSignals,
)
from terratrac.estimation.fusion_step import N_ROW
from terratrac.estimation.layout import BODY_COLUMNS, LogLayout, WheelLayout
from terratrac.estimation.net_route import NET_COLUMNS, NetRoute, fuse_net
from terratrac.estimation.net_step import NOT_DUE
from terratrac.estimation.results import ESTIMATE_COLUMNS, EstimateTable
from terratrac.estimation.settings import EstimatorConfig
from terratrac.estimation.sinkage import OnlineEstimator
from terratrac.models.arrays import FloatArray
from terratrac.models.axle import WHEEL_POSITIONS
from terratrac.robot import Robot

__all__ = ["WHEEL_QUANTITIES", "LayeredRow", "LogEstimator", "SampleFeeds", "make_estimator"]

WHEEL_QUANTITIES: tuple[str, ...] = ("wheel_speed_radps", "sinkage_m", "slip", "wheel_load_kn")
"""A wheel's readings that reach its routes as logged (its torque may come from a current)."""

Row = Mapping[str, float | bool | str]
"""One estimate row: column -> value (:attr:`LogEstimator.columns`)."""


def make_estimator(
    robot: Robot,
    config: EstimatorConfig | None,
    layout: LogLayout,
    *,
    source: str = "log",
) -> LogEstimator:
    """Return the estimator a log needs, from the robot, the settings and the log's layout.

    Parameters
    ----------
    robot
        The robot (tire, radius, mass and axles for the loads; its motor's torque
        constant and gear ratio for a motor current).
    config
        Estimator settings (None: the defaults).
    layout
        The log's wheels, columns and sensor mounting
        (:func:`~terratrac.estimation.layout.log_layout`).
    source
        The log's name in errors.

    Returns
    -------
    LogEstimator
        The one-wheel sinkage route or the fusion of every wheel's routes.

    Raises
    ------
    InputError
        If a wheel's torque comes from a motor current and the robot has no
        ``motor_torque_constant_nm_per_a``.

    Examples
    --------
    >>> from terratrac.estimation.layout import log_layout
    >>> from terratrac.robot import load_robot
    >>> robot = load_robot("default")
    >>> make_estimator(robot, None, log_layout(["time_s", "sinkage_m", "slip"])).kind
    'sinkage'
    >>> layout = log_layout(["time_s", "body_speed_mps", "wheel_speed_radps_fl",
    ...                      "motor_current_a_fl"])
    >>> make_estimator(robot, None, layout).kind
    'drive'
    """
    return LogEstimator(robot, config or EstimatorConfig(), layout, source)


class LogEstimator:
    """The estimator of one log, behind one face (built by :func:`make_estimator`).

    Attributes
    ----------
    robot, config, layout
        What it was built from.
    kind
        ``"sinkage"`` (the paper's one-wheel sinkage route) or ``"drive"`` (the
        fusion of every wheel's routes).
    estimator
        The estimator itself (:class:`OnlineEstimator` or :class:`DriveEstimator`).
    columns
        The columns of its rows and tables, in order.
    net
        The net-traction route beside the fusion (None: the log does not allow it
        or ``net.enabled`` is off; :func:`uses_net_route`).
    """

    def __init__(
        self, robot: Robot, config: EstimatorConfig, layout: LogLayout, source: str
    ) -> None:
        check_current(layout, robot, source)
        self.robot = robot
        self.config = config
        self.layout = layout
        self._wheels = layout.per_wheel
        self._first = self._wheels[0]
        self.kind = "drive" if needs_drive_estimator(layout) else "sinkage"
        self.estimator: OnlineEstimator | DriveEstimator
        if self.kind == "drive":
            drive = DriveEstimator(
                robot,
                config,
                wheels={w.position: w.routes for w in self._wheels},
                mounting=layout.mounting,
            )
            self.estimator = drive
            self._drive = drive
            self._static_load = robot.wheel_load_kn
            self.columns: tuple[str, ...] = drive.columns()
            # a streamed sample's record: the drive's own (its compiled step reads it there),
            # filled from the log's columns as mapped once
            self._feeds = SampleFeeds(self._wheels, robot, *drive.stream_inputs)
            self._bind(drive)
        else:
            self.estimator = OnlineEstimator(robot, config, passes=layout.mounting.passes)
            self.columns = ESTIMATE_COLUMNS
        self._single = layout.one_wheel  # a one-wheel log (unsuffixed columns)
        # with a slip column the slip is measured; the speeds then give no eq. 1
        self._use_slip = self._first.column("slip") is not None
        self._has_load = self._first.column("wheel_load_kn") is not None
        self.net: NetRoute | None = None
        if self.kind == "drive" and uses_net_route(layout, config):
            logged = all(w.column("wheel_load_kn") is not None for w in self._wheels)
            self.net = NetRoute(
                robot,
                config,
                layout.wheels,
                loads_logged=logged and len(self._wheels) == robot.wheels,
            )
            self.columns = (*self.columns, *NET_COLUMNS)
        # the net route's wheels: their columns in the input record
        self._net_wheels = np.array([_wheel_index(w) for w in self._wheels], dtype=np.int64)

    def _bind(self, drive: DriveEstimator) -> None:
        """Read the drive's streamed buffers and fill its input record (a copy: the copy's)."""
        self._drive_buffers = drive.stream_buffers
        self._inputs, self._modes = drive.stream_inputs
        self._feeds.bind(self._inputs, self._modes)

    def __setstate__(self, state: dict[str, object]) -> None:
        """Restore a copy (``copy.deepcopy``, pickle): bound to its own drive's records."""
        self.__dict__.update(state)
        if self.kind == "drive":
            self._bind(self._drive)

    def reset(self) -> None:
        """Forget the terrain (the input history for time order is kept)."""
        self.estimator.reset()

    def update(self, time_s: float, readings: Mapping[str, float]) -> Row:
        """Fold in one sample and return its estimate row (the columns of :attr:`columns`).

        Parameters
        ----------
        time_s
            Sample time [s].
        readings
            The log's columns at this sample by name (``sinkage_m``,
            ``wheel_torque_nm_fl``, ``body_speed_mps``, ...); a column of the
            layout that is missing here is not given at this sample.

        Returns
        -------
        Mapping
            Column -> value: the row ``terratrac estimate`` writes for the sample.
        """
        est = self.estimator
        if isinstance(est, OnlineEstimator):
            return est.update(time_s, readings["sinkage_m"], **self._one_wheel(readings))._asdict()
        inputs, modes = self._inputs, self._modes
        self._feeds.fill(readings)
        get = readings.get
        v, acc, pitch = (_scalar(get(n)) for n in BODY_COLUMNS)
        if self.net is None:
            return est.update_inputs(time_s, inputs, modes, v, acc, pitch)
        return self._with_net_row(float(time_s), v, acc, pitch, _scalar(get("imu_accel_x_mps2")))

    def _with_net_row(
        self, t: float, v: float, acc: float, pitch: float, accel_x: float
    ) -> LayeredRow:
        """Return a sample's row with the net route's columns and its fused peak.

        One compiled call (:func:`~terratrac.estimation.log_step.step_log`) steps
        the fusion and the net route and fuses the peak; where the net route's
        refit is due it refits in between and a second call fuses.
        """
        net, drive = self.net, self._drive
        assert net is not None
        row = np.empty(N_ROW)
        records = (*self._drive_buffers, *net.stream_buffer, self._net_wheels, row)
        step = log_step.step_kernel()
        static = self._static_load
        code = step(log_step.STEP, t, v, acc, pitch, accel_x, static, *records)
        if code != NOT_DUE:
            net.refit(t, code)
            step(log_step.FUSE, t, v, acc, pitch, accel_x, static, *records)
        return LayeredRow(DriveEstimate(drive, row), net.row, self.columns)

    def update_many(self, time_s: ArrayLike, columns: Mapping[str, np.ndarray]) -> EstimateTable:
        """Fold in a chunk of samples and return its table (the columns of :attr:`columns`).

        Parameters
        ----------
        time_s
            Sample times [s].
        columns
            The chunk's numeric columns by name (the log's; others are ignored).

        Returns
        -------
        EstimateTable
            One row per sample.
        """
        est = self.estimator
        if isinstance(est, OnlineEstimator):
            return est.update_many(time_s, columns["sinkage_m"], **self._one_wheel(columns))
        wheels = {w.position: self._wheel_signals(w, columns) for w in self._wheels}
        table = est.update_many(time_s, wheels, **_body(columns))
        if self.net is None:
            return table
        return self._with_net(table, wheels, columns)

    def _with_net(
        self,
        table: EstimateTable,
        wheels: Mapping[str | None, WheelSignals],
        columns: Mapping[str, np.ndarray],
    ) -> EstimateTable:
        """Return the chunk's table with the net route's columns and its fused peak."""
        assert self.net is not None
        t = np.asarray(table["time_s"], dtype=np.float64)
        n = t.size

        def body(name: str) -> np.ndarray:
            values = columns.get(name)
            return np.full(n, math.nan) if values is None else np.asarray(values, np.float64)

        def each(values: list[ArrayLike | None]) -> np.ndarray:
            return np.column_stack(
                [np.full(n, math.nan) if v is None else np.asarray(v, np.float64) for v in values]
            )

        signals = [wheels[w.position] for w in self._wheels]
        loads = [
            sig.wheel_load_kn if sig.wheel_load_kn is not None else self._load_of(w, table.columns)
            for w, sig in zip(self._wheels, signals, strict=True)
        ]
        net = self.net.update_many(
            t,
            body("body_speed_mps"),
            body("imu_accel_x_mps2"),
            body("pitch_deg"),
            each([sig.wheel_speed_radps for sig in signals]),
            each([sig.wheel_torque_nm for sig in signals]),
            each([sig.slip for sig in signals]),
            each(loads),
        )
        main = self._main_load(body("wheel_load_kn") if self._has_load else math.nan)
        cols = dict(table.columns)
        cols.update(fuse_net(cols, net, main))
        cols.update(net)
        ordered = {name: cols[name] for name in self.columns}
        ordered["route_code"] = cols["route_code"]
        return EstimateTable(ordered, reason_code=table.reason_code)

    def _load_of(self, wheel: WheelLayout, values: Mapping[str, Any]) -> Any:
        """Return a wheel's load [kN] from the fusion's output (its load transfer) or static."""
        if wheel.position is None:
            return self.robot.wheel_load_kn
        return values[f"load_kn_{wheel.position}"]

    def _main_load(self, logged: Any) -> Any:
        """Return the load of the fused envelope [kN]: a one-wheel log's logged one, else static."""
        static = self.robot.wheel_load_kn
        if self._single and self._has_load:
            return np.where(np.isfinite(logged), logged, static)
        return static

    def _one_wheel(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """Return the sinkage route's inputs besides the sinkage, from a sample or a chunk.

        A measured slip wins over the speeds (eq. 1); a load is passed where the
        log has one.
        """
        return {
            "body_speed_mps": values.get("body_speed_mps"),
            "wheel_speed_radps": None if self._use_slip else values.get("wheel_speed_radps"),
            "slip": values["slip"] if self._use_slip else None,
            "wheel_load_kn": values.get("wheel_load_kn") if self._has_load else None,
        }

    def _wheel_signals(self, wheel: WheelLayout, columns: Mapping[str, np.ndarray]) -> WheelSignals:
        """Return one wheel's columns over a chunk (a motor current as its torque)."""

        def col(quantity: str) -> np.ndarray | None:
            name = wheel.column(quantity)
            return None if name is None else columns.get(name)

        torque = self._torque(wheel, columns)
        return WheelSignals(
            wheel_speed_radps=col("wheel_speed_radps"),
            wheel_torque_nm=None if torque is None else np.asarray(torque),
            sinkage_m=col("sinkage_m"),
            slip=col("slip"),
            wheel_load_kn=col("wheel_load_kn"),
        )

    def _torque(
        self, wheel: WheelLayout, values: Mapping[str, float] | Mapping[str, np.ndarray]
    ) -> float | np.ndarray | None:
        """Return a wheel's torque [N m]: logged, else from its motor current (None: neither)."""
        name = wheel.column("wheel_torque_nm")
        if name is not None:
            return values.get(name)
        current = wheel.column("motor_current_a")
        if current is None or current not in values:
            return None
        return self.robot.wheel_torque_nm(values[current])  # check_current checked k_t


def _body(values: Mapping[str, Any]) -> dict[str, Any]:
    """Return the body's inputs of the fusion (speed, acceleration, pitch) from its columns."""
    return {name: values.get(name) for name in BODY_COLUMNS}


def _scalar(value: float | None) -> float:
    """Return a body reading as a float (NaN: not given)."""
    return math.nan if value is None else float(value)


def _wheel_index(wheel: WheelLayout) -> int:
    """Return a wheel's column in the drive step's input record (the one wheel's: the first)."""
    return 0 if wheel.position is None else WHEEL_POSITIONS.index(wheel.position)


_TORQUE = INPUT_FIELDS.index("wheel_torque_nm")
"""The input record's row of the wheel torques (a motor current's, converted)."""


class SampleFeeds:
    """Where each column of a streamed sample goes in the drive step's input record.

    Built once per log from its wheels' columns, so that a sample only gathers
    its readings and scatters them into the record
    (:meth:`~terratrac.estimation.fusion.DriveEstimator.update_inputs`).

    Parameters
    ----------
    wheels
        The log's wheels (:attr:`~terratrac.estimation.layout.LogLayout.per_wheel`).
    robot
        The robot (its motor's torque constant and gear ratio, for a motor current).
    inputs, modes
        The record ``(5, 4)`` and the mode bits it fills (no one else writes them).
    """

    def __init__(
        self,
        wheels: tuple[WheelLayout, ...],
        robot: Robot,
        inputs: FloatArray,
        modes: NDArray[np.int64],
    ) -> None:
        self.robot = robot
        feeds: list[tuple[str, int, int, int]] = []
        currents: list[tuple[str, int]] = []
        for wheel in wheels:
            k = _wheel_index(wheel)
            for quantity in (*WHEEL_QUANTITIES, "wheel_torque_nm"):
                name = wheel.column(quantity)
                if name is not None:
                    field = INPUT_FIELDS.index(quantity)
                    feeds.append((name, field, k, FIELD_MODES[field]))
            current = wheel.column("motor_current_a")
            if wheel.column("wheel_torque_nm") is None and current is not None:
                currents.append((current, k))
        #: (column, input row, wheel, mode bit) per logged reading (a logged torque among them)
        self.feeds = tuple(feeds)
        #: (column, wheel) per motor current that stands for a wheel's torque
        self.currents = tuple(currents)
        names = [name for name, *_ in feeds]
        # every feed's reading (one name: the value alone, which fills its one cell alike)
        self._gather = itemgetter(*names) if names else None
        width = len(WHEEL_POSITIONS)
        self._cells = np.array([field * width + k for _, field, k, _ in feeds], dtype=np.intp)
        self._modes = np.zeros(width, dtype=np.int64)
        for _, _, k, bit in feeds:
            self._modes[k] |= bit
        self.bind(inputs, modes)
        # whether the record holds a sample with every column: NaN outside the feeds'
        # and the currents' cells, every feed's bit set (a next such sample writes its cells)
        self._full = False

    def bind(self, inputs: FloatArray, modes: NDArray[np.int64]) -> None:
        """Fill ``inputs`` and ``modes`` from now on (a copy's: they hold the same values)."""
        self._inputs = inputs
        self._flat = inputs.reshape(-1)  # a view: the record is C-contiguous
        self._modes_out = modes

    def fill(self, readings: Mapping[str, float]) -> None:
        """Write a sample's readings into the record and their mode bits into the modes.

        A column of the layout missing from ``readings`` is not given: NaN, its bit unset.
        """
        inputs, modes = self._inputs, self._modes_out
        try:  # every column given (the usual sample): one gather, one scatter
            values = () if self._gather is None else self._gather(readings)
        except KeyError:
            self._full = False
            inputs.fill(math.nan)
            modes.fill(0)
            for name, field, k, bit in self.feeds:
                value = readings.get(name)
                if value is not None:
                    inputs[field, k] = value
                    modes[k] |= bit
        else:
            if not self._full:  # the sample before missed a column, or there was none
                inputs.fill(math.nan)
                modes[:] = self._modes
                self._full = True
            if self._gather is not None:
                self._flat[self._cells] = values
        for name, k in self.currents:
            value = readings.get(name)
            inputs[_TORQUE, k] = (
                math.nan if value is None else float(self.robot.wheel_torque_nm(value))
            )


class LayeredRow(Mapping[str, float | bool | str]):
    """A streamed row of :class:`LogEstimator`: the fusion's row under the net route's columns.

    A read-only mapping over :attr:`LogEstimator.columns`: a column of ``top``
    (the net route's and the fused peak's) is read from it, any other from
    ``base`` (the fusion's lazy row,
    :class:`~terratrac.estimation.fusion.DriveEstimate`), so that a sample builds
    only the columns the net route changes.
    """

    __slots__ = ("_base", "_columns", "_top")

    def __init__(
        self,
        base: Mapping[str, float | bool | str],
        top: Mapping[str, float | bool | str],
        columns: tuple[str, ...],
    ) -> None:
        self._base = base
        self._top = top
        self._columns = columns

    def __getitem__(self, name: str) -> float | bool | str:
        top = self._top
        return top[name] if name in top else self._base[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)

    def to_dict(self) -> dict[str, float | bool | str]:
        """Return the row as a plain dict, in column order (the fusion's row read once)."""
        base = self._base
        below = base.to_dict() if isinstance(base, DriveEstimate) else dict(base)
        top = self._top
        return {name: top[name] if name in top else below[name] for name in self._columns}


def uses_net_route(layout: LogLayout, config: EstimatorConfig) -> bool:
    """Return True when the net-traction route runs on a log of this layout.

    It needs ``net.enabled``, the forward accelerometer (``imu_accel_x_mps2``),
    the body speed and every logged wheel's torque (or motor current).
    """
    return (
        config.net.enabled
        and "imu_accel_x_mps2" in layout.imu
        and "body_speed_mps" in layout.body
        and all("torque" in w.routes for w in layout.per_wheel)
    )


def needs_drive_estimator(layout: LogLayout) -> bool:
    """Return True unless the log is the paper's one-wheel sinkage log (the classic estimate)."""
    return not layout.one_wheel or "torque" in layout.per_wheel[0].routes


def check_current(layout: LogLayout, robot: Robot, source: str) -> None:
    """Refuse a log whose torque comes from a motor current the robot cannot convert.

    Raises
    ------
    InputError
        If a wheel has ``motor_current_a`` and no ``wheel_torque_nm`` and the robot
        description has no ``motor_torque_constant_nm_per_a``.
    """
    current = any(
        "motor_current_a" in w.quantities and "wheel_torque_nm" not in w.quantities
        for w in layout.per_wheel
    )
    if current and robot.motor_torque_constant_nm_per_a is None:
        raise InputError(
            "the log has motor_current_a but the robot has no motor_torque_constant_nm_per_a "
            "(give it in the robot file, or log wheel_torque_nm)",
            source=source,
        )
