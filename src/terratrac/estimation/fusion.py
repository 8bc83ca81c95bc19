"""One soil estimate from every wheel and both routes, and the envelope of every wheel.

A robot may log every wheel (``wheel_speed_radps_fl``, ...;
:data:`~terratrac.models.axle.WHEEL_POSITIONS`)
and read the soil two ways at each: the **sinkage route** (a laser's sinkage,
eq. 8-9, :class:`~terratrac.estimation.sinkage.OnlineEstimator`) and the
**torque route** (the wheel's torque balance, eq. 16 and 3,
:class:`~terratrac.estimation.torque.TorqueEstimator`). :class:`DriveEstimator`
runs one filter per wheel and route, each at the wheel's own load, and fuses them
into one soil estimate (ln RCI and its interval) per sample:

1. **Loads** (eq. 12-13): a wheel's logged load, else the load transfer of
   :func:`~terratrac.models.load_transfer.wheel_loads` with the longitudinal
   force ``F_x = m (dV/dt + g sin beta) - F_d`` (eq. 10-11), from the logged
   acceleration ``body_accel_mps2`` (else the backward difference of the body
   speed over ``decel_window_samples`` samples) and pitch ``pitch_deg`` (else
   level ground). The rear wheels' sinkage route uses eq. 8 with
   ``Mounting.rear_passes`` passes (:class:`~terratrac.estimation.layout.Mounting`:
   2 where the rear wheels run in the front wheels' ruts and their laser reads
   from the undisturbed surface).
2. **Within a route**, the wheels' ln RCI are averaged with inverse-variance
   weights of their *statistical* variance (each filter's own, without the
   discrepancy terms: the model discrepancy, an unknown zero-slip sinkage, the
   scatter of the traction curve, which all wheels share and no number of wheels
   removes), and the discrepancy is added back as the weighted mean of the
   wheels' (fully correlated): ``sigma_r^2 = 1 / sum(w_i) + (sum(w_i d_i) /
   sum(w_i))^2``, ``w_i = 1 / s_i^2``. A wheel contributes while its estimate
   is valid and its sensors were used within ``gap_reset_s``: a wheel whose
   encoder fails drops out, and comes back when it is read again.
3. **Across routes**, the two route estimates are combined with inverse-variance
   weights. Where they disagree, a gap ``ln RCI_torque - ln RCI_sinkage`` beyond
   ``fusion.mismatch_sigma`` standard deviations of the gap (and beyond
   ``mismatch_min``), the data contradict the models: ``model_mismatch`` is
   raised and the interval is widened to span both routes' intervals (each
   route's own model could be the one that holds; on a Bekker-Wong soil the
   sinkage route reads a soil far softer and the torque route one far firmer than
   the wheel's drawbar pull says). So it is where one route's own data contradict
   its model (its ``model_mismatch``): its widened interval must not be narrowed
   by the other's as if both models held. The ``route`` column says which routes the
   answer rests on (``sinkage``, ``torque``, ``both``, ``none``).
4. **Output**: the soil's RCI and its interval, and through eq. 2, 5 and 17 the
   peak and the envelope of every wheel at its own load (``mu_peak_fl``,
   ``max_traction_kn_fl``, ...), of each axle (``max_traction_kn_front``: the
   axle's wheels summed) and, in the columns of a one-wheel estimate
   (:data:`~terratrac.estimation.results.ESTIMATE_COLUMNS`), of a wheel at the
   robot's static load (a one-wheel log: at that wheel's load).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from terratrac.estimation import fusion_step as _ds
from terratrac.estimation import output_stage as stage
from terratrac.estimation import route_step
from terratrac.estimation.layout import Mounting, Route
from terratrac.estimation.records import gather, pack
from terratrac.estimation.results import FLOAT_COLUMNS, REASON_OBJECTS, REASONS, EstimateTable
from terratrac.estimation.settings import EstimatorConfig
from terratrac.estimation.sinkage import OnlineEstimator
from terratrac.estimation.sinkage_step import new_state, reset_filters
from terratrac.estimation.torque import torque_settings
from terratrac.estimation.torque_step import new_state as new_torque_state
from terratrac.estimation.torque_step import reset_filter
from terratrac.models.arrays import FloatArray, as_float
from terratrac.models.axle import AXLE_NAMES, FRONT, REAR, WHEEL_AXLE, WHEEL_POSITIONS
from terratrac.models.drag import drag_factor_kg_per_m
from terratrac.robot import GRAVITY_MPS2, Robot

ROUTES: tuple[Route, Route] = ("sinkage", "torque")
"""The two routes to the soil."""

ROUTE_LABELS: tuple[str, ...] = ("none", "sinkage", "torque", "both")
"""The categories of the ``route`` column, by code (bit 1: sinkage route, bit 2: torque route)."""

MIN_LOAD_FRACTION = 0.05
"""A load from the load transfer is clamped below at this fraction of the static load
(a lifted wheel carries nothing, but eq. 2 needs W > 0)."""

WHEEL_OUTPUTS: tuple[str, ...] = (
    "load_kn",
    "mu_peak",
    "mu_peak_lo",
    "mu_peak_hi",
    "slip_peak",
    "max_traction_kn",
    "max_traction_kn_lo",
    "max_traction_kn_hi",
    "min_traction_kn",
)
"""Per-wheel output quantities: ``mu_peak_fl``, ``mu_peak_fl_lo``, ... (the bounds'
suffix last), at the wheel's load ``load_kn_fl`` [kN]."""

AXLE_OUTPUTS: tuple[str, ...] = (
    "max_traction_kn",
    "max_traction_kn_lo",
    "max_traction_kn_hi",
    "min_traction_kn",
)
"""Per-axle output quantities (the axle's wheels summed): ``max_traction_kn_front``, ..."""

FUSION_COLUMNS: tuple[str, ...] = (
    "route",
    "torque_weight",
    "rci_sinkage_kpa",
    "rci_torque_kpa",
    "route_gap",
)
"""Columns of the fusion: the route the answer rests on, the torque route's weight
[-], each route's RCI [kPa] and the gap ``ln RCI_torque - ln RCI_sinkage`` [-]."""


def wheel_output_column(quantity: str, position: str) -> str:
    """Return the column of a per-wheel output: ``mu_peak_lo`` at ``fl`` -> ``mu_peak_fl_lo``."""
    for bound in ("_lo", "_hi"):
        if quantity.endswith(bound):
            return f"{quantity[: -len(bound)]}_{position}{bound}"
    return f"{quantity}_{position}"


def axle_output_column(quantity: str, axle: int) -> str:
    """Return the column of a per-axle output: ``max_traction_kn_lo`` front -> ``..._front_lo``."""
    return wheel_output_column(quantity, AXLE_NAMES[axle])


@dataclass(frozen=True, slots=True)
class WheelSignals:
    """One wheel's input columns over a chunk (None: not logged).

    Attributes
    ----------
    wheel_speed_radps
        Wheel angular speed [rad/s].
    wheel_torque_nm
        Drive torque at the wheel [N m] (a motor current already converted).
    sinkage_m
        Sinkage [m].
    slip
        Measured slip [-].
    wheel_load_kn
        Wheel load [kN].
    """

    wheel_speed_radps: ArrayLike | None = None
    wheel_torque_nm: ArrayLike | None = None
    sinkage_m: ArrayLike | None = None
    slip: ArrayLike | None = None
    wheel_load_kn: ArrayLike | None = None


class DriveEstimator:
    """Fuse the sinkage and torque routes of every logged wheel into one soil estimate.

    The per-sample work (loads, every route of every wheel, the fusion) is one
    compiled step (:mod:`terratrac.estimation.fusion_step`): :meth:`update_many`
    runs it over a chunk and then the output stage over whole arrays,
    :meth:`update` runs it once and the output stage's scalar face, so the two
    take the same steps (the outputs agree to a few ulps of ``exp``).

    Parameters
    ----------
    robot
        The robot (mass, axles, CG height and drag for the loads; the tire).
    config
        Estimator settings (shared by every filter).
    wheels
        Wheel position (``"fl"``, ...; None for the one wheel of a one-wheel log)
        -> the routes it feeds (``"sinkage"``, ``"torque"``).
    mounting
        How the sinkage sensors ride: the passes N of eq. 8 under the front (or
        the one) and the rear wheels (default: one pass).

    Raises
    ------
    ValueError
        If no wheel feeds a route, a position is unknown, or a one-wheel entry
        is mixed with positions.
    """

    def __init__(
        self,
        robot: Robot,
        config: EstimatorConfig | None = None,
        *,
        wheels: Mapping[str | None, Collection[Route]],
        mounting: Mounting | None = None,
    ) -> None:
        self.robot = robot
        self.config = cfg = config or EstimatorConfig()
        if None in wheels and len(wheels) > 1:
            msg = "a one-wheel entry (None) cannot be mixed with wheel positions"
            raise ValueError(msg)
        unknown = [p for p in wheels if p is not None and p not in WHEEL_AXLE]
        if unknown:
            msg = f"unknown wheel positions {unknown}; expected {', '.join(WHEEL_POSITIONS)}"
            raise ValueError(msg)
        self.one_wheel = None in wheels
        components: list[tuple[str | None, Route]] = [
            (position, route)
            for position in sorted(
                wheels, key=lambda p: -1 if p is None else WHEEL_POSITIONS.index(p)
            )
            for route in ROUTES
            if route in wheels[position]
        ]
        if not components:
            msg = "no wheel feeds a route (a sinkage or a torque, with a slip or wheel speed)"
            raise ValueError(msg)
        self._components = tuple(components)
        self.mounting = mount = mounting or Mounting()
        front = OnlineEstimator(robot, cfg, passes=mount.passes)
        rear = OnlineEstimator(robot, cfg, passes=mount.rear_passes)
        self._out_settings, self._peak, self._braking = front.output_stage
        self._z = float(self._out_settings[stage.Z_CONF])
        sink_par: list[FloatArray] = []
        n_torque = 0
        wheel_of, route_of, slot_of = [], [], []
        for position, route in components:
            wheel_of.append(0 if position is None else WHEEL_POSITIONS.index(position))
            if route == "sinkage":
                is_rear = position is not None and WHEEL_AXLE[position] == REAR
                sink_par.append((rear if is_rear else front).output_stage[0])
                route_of.append(route_step.SINKAGE)
                slot_of.append(len(sink_par) - 1)
            else:
                route_of.append(route_step.TORQUE)
                slot_of.append(n_torque)
                n_torque += 1
        self._comp_wheel = np.array(wheel_of, dtype=np.int64)
        self._comp_route = np.array(route_of, dtype=np.int64)
        self._comp_slot = np.array(slot_of, dtype=np.int64)
        window = cfg.sinkage.decel_window_samples
        self._sink_par = np.array(sink_par or [front.output_stage[0]], dtype=np.float64)
        self._sink_states = np.stack([new_state(window) for _ in range(max(len(sink_par), 1))])
        self._torque_par = torque_settings(robot, cfg)
        self._torque_states = np.stack([new_torque_state() for _ in range(max(n_torque, 1))])
        self._dpar = self._drive_settings()
        self._dstate = _ds.new_drive_state(window, len(components))
        self._columns = self._column_names()
        #: an O(1) reader of every column of a streamed row
        self.readers = row_readers(robot, self._columns)
        self._row_readers = tuple((name, self.readers[name]) for name in self._columns)
        self._update_inputs = np.empty((5, _ds.WHEEL_MODES))  # update()'s, from its dicts
        self._update_modes = np.zeros(_ds.WHEEL_MODES, dtype=np.int64)
        # the record of a caller that fills it itself (stream_inputs), NaN and no bit until then
        self._stream_inputs = np.full((5, _ds.WHEEL_MODES), math.nan)
        self._stream_modes = np.zeros(_ds.WHEEL_MODES, dtype=np.int64)
        self._lay_out_stream()

    def _lay_out_stream(self) -> None:
        """Lay the streamed step's records in two buffers, each kept as its view there."""
        self._floats, self._float_layout = self._gather(_STREAM_FLOATS)
        self._ints, self._int_layout = self._gather(_STREAM_INTS)
        # the step's tables and settings (updated in place, never rebound), gathered once
        self._stream_tables: tuple[np.ndarray | float, ...] = (
            *self._tables(),
            self._out_settings,
            self.robot.wheel_load_kn,
        )

    def __setstate__(self, state: dict[str, object]) -> None:
        """Restore a copy (``copy.deepcopy``, pickle): its records in buffers of its own again.

        A copy's records are copies of the original's, no longer views of one buffer.
        """
        self.__dict__.update(state)
        self._lay_out_stream()

    def _gather(self, names: tuple[str, ...]) -> tuple[np.ndarray, IntArray]:
        """Lay the records ``names`` (attributes) in one buffer, each kept as its view there."""
        flat, layout, views = gather([getattr(self, name) for name in names])
        for name, view in zip(names, views, strict=True):
            setattr(self, name, view)
        return flat, layout

    def _drive_settings(self) -> FloatArray:
        """Return the drive step's settings record (:mod:`terratrac.estimation.fusion_step`)."""
        r = self.robot
        cfg = self.config
        return pack(
            _ds.N_DRIVE_SETTINGS,
            {
                _ds.MASS: r.mass_kg,
                _ds.GRAVITY: GRAVITY_MPS2,
                _ds.FRONT_AXLE: r.front_axle_m,
                _ds.REAR_AXLE: r.rear_axle_m,
                _ds.CG_HEIGHT: r.cg_height_m,
                _ds.PER_AXLE: r.wheels // 2,
                _ds.DRAG_K: drag_factor_kg_per_m(
                    r.drag_coefficient, r.frontal_area_m2, r.air_density_kgpm3
                ),
                _ds.MIN_LOAD_N: MIN_LOAD_FRACTION * r.wheel_load_kn * 1000.0,
                _ds.GAP_RESET_S: cfg.filter.gap_reset_s,
                _ds.WINDOW: cfg.sinkage.decel_window_samples,
                _ds.ROUTE_T: cfg.fusion.mismatch_sigma,
                _ds.MISMATCH_MIN: cfg.sinkage.mismatch_min,
                _ds.Z_CONF: self._z,
                _ds.ONE_WHEEL: 1.0 if self.one_wheel else 0.0,
            },
        )

    def reset(self) -> None:
        """Forget the terrain in every route of every wheel (the input history is kept)."""
        for state in self._sink_states:
            reset_filters(state)
        for state in self._torque_states:
            reset_filter(state)

    @property
    def components(self) -> tuple[tuple[str | None, Route], ...]:
        """The filters, as (wheel position, route) pairs in wheel order."""
        return self._components

    def columns(self) -> tuple[str, ...]:
        """Return the column names of the tables :meth:`update_many` returns, in order."""
        return self._columns

    def _column_names(self) -> tuple[str, ...]:
        """Build :meth:`columns` (once: every streamed row's dict reads it)."""
        names = [*_ESTIMATE_NAMES, *FUSION_COLUMNS]
        if not self.one_wheel:
            for position in WHEEL_POSITIONS:
                names += [wheel_output_column(q, position) for q in WHEEL_OUTPUTS]
                names += [f"valid_{position}", f"reason_{position}"]
            for axle in (FRONT, REAR):
                names += [axle_output_column(q, axle) for q in AXLE_OUTPUTS]
        return tuple(names)

    # -- inputs ----------------------------------------------------------------------
    def _inputs(
        self, n: int, wheels: Mapping[str | None, WheelSignals]
    ) -> tuple[list[FloatArray], NDArray[np.int64]]:
        """Return the ``(n, 4)`` inputs (om, torque, z, s, w) and each wheel's mode bits."""
        arrays = [np.full((n, _ds.WHEEL_MODES), np.nan) for _ in range(5)]
        modes = np.zeros(_ds.WHEEL_MODES, dtype=np.int64)
        for position, sig in wheels.items():
            k = 0 if position is None else WHEEL_POSITIONS.index(position)
            for array, name in zip(arrays, INPUT_FIELDS, strict=True):
                values = getattr(sig, name)
                if values is not None:
                    array[:, k] = as_float(values).ravel()
            if sig.slip is not None:
                modes[k] |= stage.SLIP_GIVEN
            if sig.wheel_load_kn is not None:
                modes[k] |= stage.LOAD_GIVEN
            if sig.wheel_speed_radps is not None:
                modes[k] |= stage.SPEED_GIVEN
        return arrays, modes

    def _tables(self) -> tuple[np.ndarray, ...]:
        """Return the component tables, states and settings the drive kernels take, in order."""
        return (
            self._comp_wheel,
            self._comp_route,
            self._comp_slot,
            self._sink_states,
            self._sink_par,
            self._torque_states,
            self._torque_par,
            self._dstate,
            self._dpar,
        )

    # -- the chunk ---------------------------------------------------------------
    def update_many(
        self,
        time_s: ArrayLike,
        wheels: Mapping[str | None, WheelSignals],
        *,
        body_speed_mps: ArrayLike | None = None,
        body_accel_mps2: ArrayLike | None = None,
        pitch_deg: ArrayLike | None = None,
    ) -> EstimateTable:
        """Fold in a chunk of samples of every wheel, continuing the current state.

        Parameters
        ----------
        time_s
            Sample times [s].
        wheels
            Position -> its signals over the chunk (the positions given at construction).
        body_speed_mps
            Body speed [m/s] (the slips of eq. 1, the acceleration, the drag).
        body_accel_mps2
            Body acceleration [m/s^2]; None: from the body speed.
        pitch_deg
            Pitch [deg]; None: level.

        Returns
        -------
        EstimateTable
            One row per sample, the columns of :meth:`columns` (``route`` as text;
            its codes in :data:`ROUTE_LABELS` order under ``route_code``, for writers).
        """
        t = np.ascontiguousarray(as_float(time_s).ravel())
        n = t.size
        nan = np.full(n, np.nan)

        def body(values: ArrayLike | None) -> FloatArray:
            return nan if values is None else np.ascontiguousarray(as_float(values).ravel())

        inputs, modes = self._inputs(n, wheels)
        rec = np.empty((n, _ds.N_RECORD))
        _ds.run_kernel()(
            t,
            body(body_speed_mps),
            body(body_accel_mps2),
            body(pitch_deg),
            *inputs,
            modes,
            *self._tables(),
            rec,
        )
        return self._table(t, rec.T)

    def update(
        self,
        time_s: float,
        wheels: Mapping[str | None, Mapping[str, float]],
        *,
        body_speed_mps: float | None = None,
        body_accel_mps2: float | None = None,
        pitch_deg: float | None = None,
    ) -> DriveEstimate:
        """Fold in one sample of every wheel and return the estimate after it (streaming).

        Parameters
        ----------
        time_s
            Sample time [s].
        wheels
            Position -> that wheel's readings by :class:`WheelSignals` field name
            (``{"fl": {"wheel_speed_radps": 3.1, "wheel_torque_nm": 250.0}}``); a
            wheel or a field left out is not given at this sample.
        body_speed_mps, body_accel_mps2, pitch_deg
            Body speed [m/s], acceleration [m/s^2] and pitch [deg] (None: not given).

        Returns
        -------
        DriveEstimate
            The row: ``estimate["mu_peak_fl"]``, ``estimate.to_dict()``.
        """
        inputs = self._update_inputs
        inputs.fill(math.nan)
        modes = self._update_modes
        modes.fill(0)
        for position, readings in wheels.items():
            k = 0 if position is None else _WHEEL_INDEX[position]
            for name, value in readings.items():
                row = _FIELD_ROW[name]
                inputs[row, k] = value
                modes[k] |= _FIELD_MODE[row]
        return self.update_inputs(
            time_s,
            inputs,
            modes,
            math.nan if body_speed_mps is None else float(body_speed_mps),
            math.nan if body_accel_mps2 is None else float(body_accel_mps2),
            math.nan if pitch_deg is None else float(pitch_deg),
        )

    def update_inputs(
        self,
        time_s: float,
        inputs: FloatArray,
        modes: NDArray[np.int64],
        body_speed_mps: float,
        body_accel_mps2: float,
        pitch_deg: float,
    ) -> DriveEstimate:
        """Fold in one sample given as the step's input record (the stream without the dicts).

        :meth:`update` fills this record from its readings; a caller that maps
        the same readings for every sample (:class:`~terratrac.estimation.front.LogEstimator`)
        fills it directly (:data:`INPUT_FIELDS`, :data:`FIELD_MODES`).

        Parameters
        ----------
        time_s
            Sample time [s].
        inputs
            ``(5, 4)`` float64: per :data:`INPUT_FIELDS` row (wheel speed [rad/s],
            torque [N m], sinkage [m], slip [-], load [kN]), each wheel's reading
            in :data:`~terratrac.models.axle.WHEEL_POSITIONS` order (the one wheel
            of a one-wheel log first); NaN: not given.
        modes
            Per wheel, the :data:`FIELD_MODES` bits of the fields given.
        body_speed_mps, body_accel_mps2, pitch_deg
            Body speed [m/s], acceleration [m/s^2] and pitch [deg] (NaN: not given).

        Returns
        -------
        DriveEstimate
            The row, as :meth:`update` returns it.
        """
        row = np.empty(_ds.N_ROW)
        _ds.step_kernel()(
            float(time_s),
            body_speed_mps,
            body_accel_mps2,
            pitch_deg,
            inputs,
            modes,
            *self._stream_tables,
            row,
        )
        return DriveEstimate(self, row)

    @property
    def stream_inputs(self) -> tuple[FloatArray, NDArray[np.int64]]:
        """The streamed step's input record ``(5, 4)`` and mode bits (in :attr:`stream_buffers`).

        Only their caller writes them (:meth:`update` has its own): it fills them
        and passes them to :meth:`update_inputs` or to a compiled step that takes
        the buffers.
        """
        return self._stream_inputs, self._stream_modes

    @property
    def stream_buffers(
        self,
    ) -> tuple[FloatArray, NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
        """The streamed step's records in two buffers, with their layouts (``records.gather``).

        ``(floats, float_layout, ints, int_layout)``: the floats are the sinkage
        states and settings, the torque states and settings, the drive state and
        settings, the output stage's settings (the order of
        :func:`~terratrac.estimation.fusion_step.step_drive`'s arguments) and the
        input record; the ints the mode bits and the component tables (wheel, route, slot).
        """
        return self._floats, self._float_layout, self._ints, self._int_layout

    # -- outputs -------------------------------------------------------------------
    def _table(self, t: FloatArray, rec: FloatArray) -> EstimateTable:
        """Write the output table of a chunk from the step's record (``(27, n)``)."""
        valid = rec[_ds.R_VALID] > 0.0
        reason = rec[_ds.R_REASON].astype(np.int8)
        code = rec[_ds.R_ROUTE].astype(np.int8)
        main = None
        if self.one_wheel:
            main = np.where(np.isfinite(rec[_ds.R_LOAD]), rec[_ds.R_LOAD], self.robot.wheel_load_kn)
        cols = self._emit(t, rec, valid, main, first=True)
        cols["valid"] = valid
        cols["used"] = rec[_ds.R_USED] > 0.0
        cols["model_mismatch"] = rec[_ds.R_MISMATCH] > 0.0
        cols["reason"] = REASON_OBJECTS[reason]
        cols["route"] = _ROUTE_OBJECTS[code]
        cols["torque_weight"] = rec[_ds.R_WT].copy()
        with np.errstate(over="ignore"):
            cols["rci_sinkage_kpa"] = np.exp(rec[_ds.R_XS])
            cols["rci_torque_kpa"] = np.exp(rec[_ds.R_XT])
        cols["route_gap"] = rec[_ds.R_GAP].copy()
        if not self.one_wheel:
            labels = np.asarray([*REASONS, "not_logged"], dtype=object)
            done: list[tuple[FloatArray, dict[str, np.ndarray]]] = []
            for k, position in enumerate(WHEEL_POSITIONS):
                load = rec[_ds.R_LOAD + k]
                # the left and right wheels of an axle often share a load (eq. 12-13):
                # their envelopes are the same arrays, computed once
                same = next((w for seen, w in done if np.array_equal(seen, load)), None)
                if same is None:
                    wheel = self._emit(t, rec, valid, load, first=False)
                    wheel["load_kn"] = load.copy()
                    done.append((load, wheel))
                else:  # copies, so that no two columns are one array
                    wheel = {q: v.copy() for q, v in same.items()}
                for q in WHEEL_OUTPUTS:
                    cols[wheel_output_column(q, position)] = wheel[q]
                cols[f"valid_{position}"] = rec[_ds.R_WVALID + k] > 0.0
                cols[f"reason_{position}"] = labels[rec[_ds.R_WREASON + k].astype(np.int64)]
            self._axle_columns(cols)
        table = {name: cols[name] for name in self.columns()}
        table["route_code"] = code  # the route as codes, for writers
        return EstimateTable(table, reason_code=reason)

    def _emit(
        self,
        t: FloatArray,
        rec: FloatArray,
        valid: NDArray[np.bool_],
        load: FloatArray | None,
        *,
        first: bool,
    ) -> dict[str, np.ndarray]:
        """Return the one-wheel columns at ``load`` (None: static) from the fused ln RCI."""
        out = np.empty((stage.N_OUTPUTS, t.size))
        out[stage.O_TIME] = t
        if first:
            out[stage.O_SLIP] = rec[_ds.R_SLIP]
            out[stage.O_GAP] = rec[_ds.R_BAND]
            out[stage.O_RCI_RAW] = rec[_ds.R_RAW]
        else:
            out[stage.O_SLIP : stage.O_RCI_RAW + 1] = np.nan
        out[stage.O_BN] = self.robot.wheel_load_kn if load is None else load
        out[stage.O_RCI] = rec[_ds.R_X]
        out[stage.O_RCI_LO] = rec[_ds.R_SLO]
        out[stage.O_MU] = rec[_ds.R_SHI]
        stage.emit_many(self._out_settings, self._peak, self._braking, out, valid)
        return dict(zip(FLOAT_COLUMNS, out, strict=True))

    def _axle_columns(self, cols: dict[str, np.ndarray]) -> None:
        """Add each axle's envelope: its wheels' summed (the robot's wheels per axle)."""
        per_axle = self.robot.wheels // 2
        for axle in (FRONT, REAR):
            positions = [p for p in WHEEL_POSITIONS if WHEEL_AXLE[p] == axle]
            for q in AXLE_OUTPUTS:
                mean = np.mean([cols[wheel_output_column(q, p)] for p in positions], axis=0)
                cols[axle_output_column(q, axle)] = per_axle * mean


_STREAM_FLOATS = (
    "_sink_states",
    "_sink_par",
    "_torque_states",
    "_torque_par",
    "_dstate",
    "_dpar",
    "_out_settings",
    "_stream_inputs",
)
"""The float records of the streamed step's buffer, in the order of
:func:`~terratrac.estimation.fusion_step.step_drive`'s arguments, then its input record."""
_STREAM_INTS = ("_stream_modes", "_comp_wheel", "_comp_route", "_comp_slot")
"""The int records of the streamed step's buffer: the mode bits, then the component tables."""

_ROUTE_OBJECTS = np.asarray(ROUTE_LABELS, dtype=object)
"""The route labels as an object array (``_ROUTE_OBJECTS[code]``)."""

_WHEEL_INDEX = {p: k for k, p in enumerate(WHEEL_POSITIONS)}
INPUT_FIELDS: tuple[str, ...] = (
    "wheel_speed_radps",
    "wheel_torque_nm",
    "sinkage_m",
    "slip",
    "wheel_load_kn",
)
"""The rows of a streamed step's input record (:meth:`DriveEstimator.update_inputs`)."""
_FIELD_ROW = {name: k for k, name in enumerate(INPUT_FIELDS)}
FIELD_MODES: tuple[int, ...] = (stage.SPEED_GIVEN, 0, 0, stage.SLIP_GIVEN, stage.LOAD_GIVEN)
"""The mode bit each input field sets (a torque or a sinkage only makes its route run)."""
_FIELD_MODE = np.array(FIELD_MODES, dtype=np.int64)
_FLOAT_INDEX = {name: i for i, name in enumerate(FLOAT_COLUMNS)}


class DriveEstimate(Mapping[str, float | bool | str]):
    """One row of a drive estimate, read lazily by column name (:meth:`DriveEstimator.update`).

    A read-only mapping over :meth:`DriveEstimator.columns`: ``row["rci_kpa"]``,
    ``row["max_traction_kn_front"]``; :meth:`to_dict` copies it.
    """

    __slots__ = ("_est", "_row")

    def __init__(self, estimator: DriveEstimator, row: FloatArray) -> None:
        self._est = estimator
        self._row = row

    def __getitem__(self, name: str) -> float | bool | str:
        reader = self._est.readers.get(name)
        if reader is None:
            raise KeyError(name)
        return reader(self._row)

    def __iter__(self) -> Iterator[str]:
        return iter(self._est.columns())

    def __len__(self) -> int:
        return len(self._est.columns())

    def wheel_loads_kn(self) -> FloatArray:
        """Return each wheel's load [kN] in :data:`~terratrac.models.axle.WHEEL_POSITIONS` order.

        The logged load where the sample gave one, else the load transfer's
        (eq. 12-13); a one-wheel log's first (NaN: not given). A view of the row's record.
        """
        return self._row[_ds.R_LOAD : _ds.R_LOAD + _ds.WHEEL_MODES]

    def read(self, readers: Sequence[RowReader]) -> list[float | bool | str]:
        """Return the columns of ``readers`` (of :attr:`DriveEstimator.readers`), in order."""
        row = self._row
        return [read(row) for read in readers]

    def to_dict(self) -> dict[str, float | bool | str]:
        """Return the row as a plain dict, in column order."""
        row = self._row
        return {name: read(row) for name, read in self._est._row_readers}


IntArray = NDArray[np.int64]
"""An int64 array (the component tables, the mode bits, a buffer's layout)."""

RowReader = Callable[[FloatArray], float | bool | str]
"""Reads one column of a streamed row from the step's row (its record, then its outputs)."""


def row_readers(robot: Robot, columns: Sequence[str]) -> dict[str, RowReader]:
    """Return an O(1) reader of every column of a streamed row (:class:`DriveEstimate`).

    Parameters
    ----------
    robot
        The robot (its wheels per axle, for the axles' sums).
    columns
        The estimator's columns (:meth:`DriveEstimator.columns`).

    Returns
    -------
    dict
        Column -> ``reader(row)``, of the row
        (:func:`~terratrac.estimation.fusion_step.step_drive`'s: the record, then
        the outputs' rows).
    """
    readers: dict[str, RowReader] = {}

    def at(row: int, j: int) -> int:
        return _ds.N_RECORD + row * stage.N_OUTPUTS + j

    def output(row: int, j: int) -> RowReader:
        i = at(row, j)
        return lambda r: float(r[i])

    def record(i: int) -> RowReader:
        return lambda r: float(r[i])

    def flag(i: int) -> RowReader:
        return lambda r: bool(r[i] > 0.0)

    def wheel_reason(i: int) -> RowReader:
        return lambda r: REASONS[int(r[i])] if r[i] >= 0.0 else "not_logged"

    def axle_sum(rows: list[int], j: int) -> RowReader:
        per_axle = robot.wheels // 2
        cells = [at(row, j) for row in rows]
        return lambda r: per_axle * (sum(float(r[i]) for i in cells) / len(cells))

    for name, i in _FLOAT_INDEX.items():
        readers[name] = output(0, i)
    readers.update(
        valid=flag(_ds.R_VALID),
        used=flag(_ds.R_USED),
        model_mismatch=flag(_ds.R_MISMATCH),
        reason=lambda r: REASONS[int(r[_ds.R_REASON])],
        route=lambda r: ROUTE_LABELS[int(r[_ds.R_ROUTE])],
        torque_weight=record(_ds.R_WT),
        rci_sinkage_kpa=lambda r: math.exp(r[_ds.R_XS]),
        rci_torque_kpa=lambda r: math.exp(r[_ds.R_XT]),
        route_gap=record(_ds.R_GAP),
    )
    for k, position in enumerate(WHEEL_POSITIONS):
        for q in WHEEL_OUTPUTS:
            name = wheel_output_column(q, position)
            readers[name] = (
                record(_ds.R_LOAD + k) if q == "load_kn" else output(1 + k, _FLOAT_INDEX[q])
            )
        readers[f"valid_{position}"] = flag(_ds.R_WVALID + k)
        readers[f"reason_{position}"] = wheel_reason(_ds.R_WREASON + k)
    for axle in (FRONT, REAR):
        rows = [1 + k for k, p in enumerate(WHEEL_POSITIONS) if WHEEL_AXLE[p] == axle]
        for q in AXLE_OUTPUTS:
            readers[axle_output_column(q, axle)] = axle_sum(rows, _FLOAT_INDEX[q])
    return {name: readers[name] for name in columns}


_ESTIMATE_NAMES: tuple[str, ...] = (*FLOAT_COLUMNS, "valid", "used", "model_mismatch", "reason")
"""The columns of a one-wheel estimate, which a drive estimate starts with."""


__all__ = [
    "AXLE_OUTPUTS",
    "FIELD_MODES",
    "FUSION_COLUMNS",
    "INPUT_FIELDS",
    "ROUTES",
    "ROUTE_LABELS",
    "WHEEL_OUTPUTS",
    "DriveEstimate",
    "DriveEstimator",
    "Route",
    "WheelSignals",
    "axle_output_column",
    "wheel_output_column",
]
