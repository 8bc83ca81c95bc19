"""One soil estimate from every wheel and both routes, and the envelope of every wheel.

A robot may log every wheel (``wheel_speed_radps_fl``, ...;
:data:`~terratrac.models.axle.WHEEL_POSITIONS`)
and read the soil two ways at each: the **sinkage route** (a laser's sinkage,
eq. 8-9, :class:`~terratrac.estimation.estimator.OnlineEstimator`) and the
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
   ``EstimatorConfig.rear_passes`` passes (2 where the rear wheels run in the
   front wheels' ruts and their laser reads from the undisturbed surface).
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
   ``route_mismatch_sigma`` standard deviations of the gap (and beyond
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
   (:data:`~terratrac.estimation.estimator.ESTIMATE_COLUMNS`), of a wheel at the
   robot's static load (a one-wheel log: at that wheel's load).
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from terratrac.estimation import _step
from terratrac.estimation._step import OK, REASONS
from terratrac.estimation.estimator import (
    _FLOAT_COLUMNS,
    _REASON_OBJECTS,
    EstimateTable,
    EstimatorConfig,
    OnlineEstimator,
    RouteRecursion,
)
from terratrac.estimation.torque import TorqueEstimator
from terratrac.models._array import FloatArray, as_float
from terratrac.models.axle import AXLE_NAMES, FRONT, REAR, WHEEL_AXLE, WHEEL_POSITIONS
from terratrac.models.drag import aerodynamic_drag_n
from terratrac.models.load_transfer import wheel_loads
from terratrac.robot import GRAVITY_MPS2, Robot

Route = Literal["sinkage", "torque"]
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

    def routes(self) -> tuple[Route, ...]:
        """Return the routes these signals feed (a route needs its sensor and a slip)."""
        has_slip = self.slip is not None or self.wheel_speed_radps is not None
        found: list[Route] = []
        if has_slip and self.sinkage_m is not None:
            found.append("sinkage")
        if has_slip and self.wheel_torque_nm is not None:
            found.append("torque")
        return tuple(found)


@dataclass
class _Component:
    """One wheel's filter of one route, and when its sensors were last used."""

    position: str | None
    route: Route
    estimator: OnlineEstimator | TorqueEstimator
    last_used_s: float = -math.inf


class DriveEstimator:
    """Fuse the sinkage and torque routes of every logged wheel into one soil estimate.

    Parameters
    ----------
    robot
        The robot (mass, axles, CG height and drag for the loads; the tire).
    config
        Estimator settings (shared by every filter).
    wheels
        Wheel position (``"fl"``, ...; None for the one wheel of a one-wheel log)
        -> the routes it feeds (``"sinkage"``, ``"torque"``).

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
        rear_cfg = replace(cfg, passes=cfg.rear_passes)
        self._components: list[_Component] = []
        for position in sorted(wheels, key=lambda p: -1 if p is None else WHEEL_POSITIONS.index(p)):
            for route in ROUTES:
                if route not in wheels[position]:
                    continue
                rear = position is not None and WHEEL_AXLE[position] == REAR
                est: OnlineEstimator | TorqueEstimator
                if route == "sinkage":
                    est = OnlineEstimator(robot, rear_cfg if rear else cfg)
                else:
                    est = TorqueEstimator(robot, cfg)
                self._components.append(_Component(position, route, est))
        if not self._components:
            msg = "no wheel feeds a route (a sinkage or a torque, with a slip or wheel speed)"
            raise ValueError(msg)
        out = OnlineEstimator(robot, cfg)
        self._out_settings, self._peak, self._braking = out.output_stage
        self._z = float(self._out_settings[_step.Z_CONF])
        self._speeds = np.empty((2, 0))  # (t, V) of the last samples, for the acceleration

    @property
    def components(self) -> tuple[tuple[str | None, Route], ...]:
        """The filters, as (wheel position, route) pairs in wheel order."""
        return tuple((c.position, c.route) for c in self._components)

    def columns(self) -> tuple[str, ...]:
        """Return the column names of the tables :meth:`update_many` returns, in order."""
        names = [*_ESTIMATE_NAMES, *FUSION_COLUMNS]
        if not self.one_wheel:
            for position in WHEEL_POSITIONS:
                names += [wheel_output_column(q, position) for q in WHEEL_OUTPUTS]
                names += [f"valid_{position}", f"reason_{position}"]
            for axle in (FRONT, REAR):
                names += [axle_output_column(q, axle) for q in AXLE_OUTPUTS]
        return tuple(names)

    # -- loads -------------------------------------------------------------------
    def _acceleration(self, t: FloatArray, v: FloatArray | None) -> FloatArray:
        """Backward difference of the body speed over ``decel_window_samples`` samples."""
        n = t.size
        if v is None:
            return np.zeros(n)
        m = self.config.decel_window_samples
        hist = self._speeds
        tt = np.concatenate([hist[0], t])
        vv = np.concatenate([hist[1], v])
        k = hist.shape[1]
        acc = np.zeros(n)
        idx = np.arange(k, k + n)
        old = idx - m
        ok = old >= 0
        with np.errstate(invalid="ignore", divide="ignore"):
            a = (vv[idx[ok]] - vv[old[ok]]) / (tt[idx[ok]] - tt[old[ok]])
        acc[ok] = np.where(np.isfinite(a), a, 0.0)
        self._speeds = np.stack([tt[-m:], vv[-m:]])
        return acc

    def axle_loads_kn(
        self,
        acceleration_mps2: FloatArray,
        pitch_deg: FloatArray,
        body_speed_mps: FloatArray,
    ) -> FloatArray:
        """Return the loads of one front and one rear wheel [kN] (eq. 12-13), shape ``(n, 2)``.

        Parameters
        ----------
        acceleration_mps2
            Body acceleration dV/dt [m/s^2].
        pitch_deg
            Pitch beta [deg] (nose up positive).
        body_speed_mps
            Body speed [m/s], for the drag of eq. 11 (NaN: no drag).

        Returns
        -------
        numpy.ndarray
            ``[:, FRONT]`` and ``[:, REAR]`` [kN], clamped below at
            :data:`MIN_LOAD_FRACTION` of the static load.
        """
        r = self.robot
        beta = np.radians(pitch_deg)
        drag = np.nan_to_num(
            aerodynamic_drag_n(
                body_speed_mps, r.drag_coefficient, r.frontal_area_m2, r.air_density_kgpm3
            )
        )
        weight = r.mass_kg * GRAVITY_MPS2 * np.cos(beta)
        fx = r.mass_kg * (acceleration_mps2 + GRAVITY_MPS2 * np.sin(beta)) - drag  # eq. 10
        loads = wheel_loads(
            weight,
            fx,
            r.front_axle_m,
            r.rear_axle_m,
            r.cg_height_m,
            r.wheels // 2,
            min_load_n=MIN_LOAD_FRACTION * r.wheel_load_kn * 1000.0,
        )
        return np.asarray(loads / 1000.0, dtype=np.float64)

    # -- the chunk ----------------------------------------------------------------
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
            One row per sample, the columns of :meth:`columns`; ``route`` as
            text (``route_code`` in :data:`ROUTE_LABELS` order is in the
            columns as well, for writers).
        """
        t = as_float(time_s).ravel()
        n = t.size
        v = None if body_speed_mps is None else as_float(body_speed_mps).ravel()
        if body_accel_mps2 is not None:
            acc = np.nan_to_num(as_float(body_accel_mps2).ravel())
            self._acceleration(t, v)  # keeps the speed history continuous
        else:
            acc = self._acceleration(t, v)
        pitch = np.zeros(n) if pitch_deg is None else np.nan_to_num(as_float(pitch_deg).ravel())
        axle_loads = (
            None
            if self.one_wheel
            else self.axle_loads_kn(acc, pitch, np.full(n, np.nan) if v is None else v)
        )
        loads: dict[str | None, FloatArray | None] = {}
        for position in {c.position for c in self._components} | (
            set() if self.one_wheel else set(WHEEL_POSITIONS)
        ):
            given = wheels.get(position, WheelSignals()).wheel_load_kn
            if given is not None:
                loads[position] = as_float(given).ravel()
            elif axle_loads is not None and position is not None:
                loads[position] = axle_loads[:, WHEEL_AXLE[position]]
            else:
                loads[position] = None
        recs = [
            self._advance(c, t, wheels[c.position], v, loads[c.position]) for c in self._components
        ]
        return self._fuse(t, recs, loads)

    def _advance(
        self,
        c: _Component,
        t: FloatArray,
        sig: WheelSignals,
        v: FloatArray | None,
        load: FloatArray | None,
    ) -> RouteRecursion:
        """Run one component's recursion over the chunk; update when it was last used."""
        if c.route == "sinkage":
            assert isinstance(c.estimator, OnlineEstimator)
            rec = c.estimator.advance_many(
                t,
                _given(sig.sinkage_m),
                body_speed_mps=v,
                wheel_speed_radps=sig.wheel_speed_radps,
                slip=sig.slip,
                wheel_load_kn=load,
            )
        else:
            assert isinstance(c.estimator, TorqueEstimator)
            rec = c.estimator.advance_many(
                t,
                _given(sig.wheel_torque_nm),
                body_speed_mps=v,
                wheel_speed_radps=sig.wheel_speed_radps,
                slip=sig.slip,
                wheel_load_kn=load,
            )
        return rec

    def _fresh(self, c: _Component, t: FloatArray, rec: RouteRecursion) -> NDArray[np.bool_]:
        """Return where a component's estimate may enter the fusion (valid, recently read)."""
        used_t = np.where(rec.used, t, -np.inf)
        last = np.maximum.accumulate(np.concatenate([[c.last_used_s], used_t]))[1:]
        if last.size:
            c.last_used_s = float(last[-1])
        return rec.valid & (t - last <= self.config.gap_reset_s)

    def _fuse(
        self,
        t: FloatArray,
        recs: list[RouteRecursion],
        loads: Mapping[str | None, FloatArray | None],
    ) -> EstimateTable:
        """Fuse the components' held estimates per sample and write the output table."""
        n = t.size
        fresh = [self._fresh(c, t, r) for c, r in zip(self._components, recs, strict=True)]
        valid_any = [r.valid for r in recs]
        route_x: dict[Route, FloatArray] = {}
        route_var: dict[Route, tuple[FloatArray, FloatArray]] = {}
        route_ok: dict[Route, NDArray[np.bool_]] = {}
        route_flag: dict[Route, NDArray[np.bool_]] = {}
        with np.errstate(invalid="ignore", divide="ignore"):
            for route in ROUTES:
                idx = [i for i, c in enumerate(self._components) if c.route == route]
                if not idx:
                    continue
                # fresh components where any is fresh, else every valid one (the hold)
                any_fresh = np.logical_or.reduce([fresh[i] for i in idx])
                info = np.zeros(n)
                total = np.zeros(n)
                shared_lo = np.zeros(n)
                shared_hi = np.zeros(n)
                flag = np.zeros(n, dtype=bool)
                for i in idx:
                    take = np.where(any_fresh, fresh[i], valid_any[i])
                    lo, hi = recs[i].sigma, recs[i].sigma_upper
                    stat = np.minimum(recs[i].sigma_statistical, lo)
                    var = np.maximum(stat * stat, 1e-12)
                    wgt = np.where(take, 1.0 / var, 0.0)
                    info += wgt
                    total += np.where(take, wgt * recs[i].ln_rci, 0.0)
                    # the discrepancy terms, shared by the wheels: weighted, not averaged out
                    shared_lo += np.where(take, wgt * np.sqrt(lo * lo - stat * stat), 0.0)
                    above = np.sqrt(np.maximum(hi * hi - stat * stat, 0.0))
                    shared_hi += np.where(take, wgt * above, 0.0)
                    flag |= take & recs[i].mismatch
                ok = info > 0.0
                route_ok[route] = ok
                route_x[route] = np.where(ok, total / info, np.nan)
                route_var[route] = (
                    np.where(ok, 1.0 / info + (shared_lo / info) ** 2, np.nan),
                    np.where(ok, 1.0 / info + (shared_hi / info) ** 2, np.nan),
                )
                route_flag[route] = flag
            x, var, code, torque_weight, gap, disagree = self._combine(
                n, route_x, route_var, route_ok, route_flag
            )
        valid = code > 0
        mismatch = valid & (
            disagree
            | np.logical_or.reduce([route_flag[r] for r in route_flag] or [np.zeros(n, dtype=bool)])
        )
        used = np.logical_or.reduce([r.used for r in recs])
        reason = self._reasons(recs, valid, used)
        first = recs[0].out
        # the one-wheel columns: at the logged wheel's load (one-wheel log) or the static load
        main_load = loads.get(None) if self.one_wheel else None
        cols = self._emit(t, x, var, valid, main_load, first)
        cols["valid"] = valid
        cols["used"] = used
        cols["model_mismatch"] = mismatch
        cols["reason"] = _REASON_OBJECTS[reason]
        cols["route"] = np.asarray(ROUTE_LABELS, dtype=object)[code]
        cols["torque_weight"] = torque_weight
        cols["rci_sinkage_kpa"] = np.exp(route_x.get("sinkage", np.full(n, np.nan)))
        cols["rci_torque_kpa"] = np.exp(route_x.get("torque", np.full(n, np.nan)))
        cols["route_gap"] = gap
        if not self.one_wheel:
            self._wheel_columns(cols, t, x, var, valid, loads, recs)
        table = {name: cols[name] for name in self.columns()}
        table["route_code"] = code.astype(np.int8)  # the route as codes, for writers
        return EstimateTable(table, reason_code=reason)

    def _combine(
        self,
        n: int,
        route_x: Mapping[Route, FloatArray],
        route_var: Mapping[Route, tuple[FloatArray, FloatArray]],
        route_ok: Mapping[Route, NDArray[np.bool_]],
        route_flag: Mapping[Route, NDArray[np.bool_]],
    ) -> tuple[
        FloatArray,
        tuple[FloatArray, FloatArray],
        NDArray[np.intp],
        FloatArray,
        FloatArray,
        NDArray[np.bool_],
    ]:
        """Combine the two routes' estimates into one.

        Returns ``(ln RCI, (var below, var above), route, torque weight, gap,
        disagree)``; the weights come from the mean of each route's two variances.
        """
        cfg = self.config
        none = np.zeros(n, dtype=bool)
        nan = np.full(n, np.nan)
        s_ok = route_ok.get("sinkage", none)
        t_ok = route_ok.get("torque", none)
        xs = route_x.get("sinkage", nan)
        xt = route_x.get("torque", nan)
        vs_lo, vs_hi = route_var.get("sinkage", (nan, nan))
        vt_lo, vt_hi = route_var.get("torque", (nan, nan))
        vs = 0.5 * (vs_lo + vs_hi)
        vt = 0.5 * (vt_lo + vt_hi)
        gap = np.where(s_ok & t_ok, xt - xs, np.nan)
        # the gap's sd from the sides that face each other
        sd = np.sqrt(np.where(gap > 0, vs_hi + vt_lo, vs_lo + vt_hi))
        disagree = (
            s_ok
            & t_ok
            & (np.abs(gap) > cfg.route_mismatch_sigma * sd)
            & (np.abs(gap) > cfg.mismatch_min)
        )
        both = s_ok & t_ok
        # a route whose own data contradict its model (its flag) cannot narrow the other's
        # interval: the product of the two is then no answer, their union is
        flagged = route_flag.get("sinkage", none) | route_flag.get("torque", none)
        union = disagree | (both & flagged)
        w_t = np.where(both, vs / (vs + vt), np.where(t_ok, 1.0, 0.0))
        w_t = np.where(s_ok | t_ok, w_t, np.nan)
        x = np.where(t_ok, xt, xs)
        x = np.where(both, w_t * xt + (1.0 - w_t) * xs, x)
        out: list[FloatArray] = []
        z = self._z
        for v_s, v_t, sign in ((vs_lo, vt_lo, -1.0), (vs_hi, vt_hi, 1.0)):
            side = np.asarray(np.where(t_ok, v_t, v_s), dtype=np.float64)
            side = np.where(both, v_s * v_t / (v_s + v_t), side)
            # Routes that disagree: the interval spans both routes' intervals around the
            # weighted estimate (what the data allow under either model), not one of them
            reach = np.maximum(
                sign * (xs - x) + z * np.sqrt(v_s), sign * (xt - x) + z * np.sqrt(v_t)
            )
            out.append(np.where(union, (np.maximum(reach, 0.0) / z) ** 2, side))
        code = np.where(both, 3, np.where(t_ok, 2, np.where(s_ok, 1, 0)))
        return x, (out[0], out[1]), code, w_t, gap, disagree

    def _reasons(
        self, recs: list[RouteRecursion], valid: NDArray[np.bool_], used: NDArray[np.bool_]
    ) -> NDArray[np.int8]:
        """Return ``ok`` where a component used the sample and the answer is valid, else why."""
        reason = recs[0].code.copy()
        for r in recs[1:]:
            # a component that is warming up or used the sample says more than a fault of another
            better = (reason != OK) & (r.code == OK)
            reason = np.where(better, r.code, reason)
        warming = ~valid & (reason == OK)
        reason = np.where(valid & used, np.int8(OK), reason)
        reason = np.where(warming, np.int8(REASONS.index("warming_up")), reason)
        return reason.astype(np.int8)

    def _emit(
        self,
        t: FloatArray,
        x: FloatArray,
        var: tuple[FloatArray, FloatArray],
        valid: NDArray[np.bool_],
        load: FloatArray | None,
        first: FloatArray,
    ) -> dict[str, np.ndarray]:
        """Return the one-wheel columns at ``load`` (None: static) from ln RCI and its variance."""
        n = t.size
        out = np.empty((_step.N_OUTPUTS, n))
        out[_step.O_TIME] = t
        out[_step.O_SLIP] = first[_step.O_SLIP]
        out[_step.O_GAP] = first[_step.O_GAP]
        out[_step.O_RCI_RAW] = first[_step.O_RCI_RAW]
        out[_step.O_BN] = self.robot.wheel_load_kn if load is None else load
        out[_step.O_RCI] = x
        out[_step.O_RCI_LO] = np.sqrt(var[0])
        out[_step.O_MU] = np.sqrt(var[1])
        _step.emit_many(self._out_settings, self._peak, self._braking, out, valid)
        return dict(zip(_FLOAT_COLUMNS, out, strict=True))

    def _wheel_columns(
        self,
        cols: dict[str, np.ndarray],
        t: FloatArray,
        x: FloatArray,
        var: tuple[FloatArray, FloatArray],
        valid: NDArray[np.bool_],
        loads: Mapping[str | None, FloatArray | None],
        recs: list[RouteRecursion],
    ) -> None:
        """Add every wheel's envelope at its load, its validity and reason, and the axles' sums."""
        n = t.size
        nan = np.full(n, np.nan)
        for position in WHEEL_POSITIONS:
            load = loads.get(position)
            wheel = self._emit(t, x, var, valid, load, np.full((_step.N_OUTPUTS, n), np.nan))
            wheel["load_kn"] = self.robot.wheel_load_kn * np.ones(n) if load is None else load
            for q in WHEEL_OUTPUTS:
                cols[wheel_output_column(q, position)] = wheel.get(q, nan)
            mine = [
                r for c, r in zip(self._components, recs, strict=True) if c.position == position
            ]
            cols[f"valid_{position}"] = (
                np.logical_or.reduce([r.valid for r in mine]) if mine else np.zeros(n, dtype=bool)
            )
            code = mine[0].code if mine else np.full(n, -1, dtype=np.int8)
            labels = np.asarray([*REASONS, "not_logged"], dtype=object)
            cols[f"reason_{position}"] = labels[code]
        per_axle = self.robot.wheels // 2
        for axle in (FRONT, REAR):
            positions = [p for p in WHEEL_POSITIONS if WHEEL_AXLE[p] == axle]
            for q in AXLE_OUTPUTS:
                mean = np.mean([cols[wheel_output_column(q, p)] for p in positions], axis=0)
                cols[axle_output_column(q, axle)] = per_axle * mean


def _given(values: ArrayLike | None) -> FloatArray:
    """Return a column a component needs (it exists by construction) as float64."""
    if values is None:  # pragma: no cover - a component exists only for given signals
        msg = "a route's sensor column is missing"
        raise ValueError(msg)
    return as_float(values)


_ESTIMATE_NAMES: tuple[str, ...] = (*_FLOAT_COLUMNS, "valid", "used", "model_mismatch", "reason")
"""The columns of a one-wheel estimate, which a drive estimate starts with."""


__all__ = [
    "AXLE_OUTPUTS",
    "FUSION_COLUMNS",
    "ROUTES",
    "ROUTE_LABELS",
    "WHEEL_OUTPUTS",
    "DriveEstimator",
    "Route",
    "WheelSignals",
    "axle_output_column",
    "wheel_output_column",
]
