"""The online traction estimator: slip and sinkage in, traction peak out.

Pipeline per sample (paper Fig. 1, section III): slip S (eq. 1, or measured) and
sinkage z give the soil's rating cone index RCI through the Willoughby model
(eq. 8); a recursive least squares filter with forgetting smooths it; the RCI
and the wheel load W give the mobility number Bn (eq. 2), the exact traction
peak mu_p, S_p of eq. 5 and the traction envelope of eq. 17.

terratrac estimates the soil (RCI) rather than Bn: RCI is the property of the
soil, while Bn also moves with the wheel load (load transfer, eq. 12-13).
Raised to the third power, eq. 8 is a regression that is linear in a soil
parameter,

    S = theta * phi(z, W),   theta = RCI^5,   phi = G z^3 / W^5,

so the filter is a *bias-compensated* RLS (Sakai and Arase; Zheng): slip noise
is additive in S (the regression's output), and the sinkage noise in the
regressor phi is removed from the filter's moments by the Hermite identities of
:meth:`~terratrac.models.protocols.WilloughbyInversion.regressor`. Samples are
weighted by the inverse slip-noise variance. Unlike averaging the per-sample
inversion of eq. 9 (ln RCI from ln S and ln z), this is unbiased when the slip
is close to its noise floor: a slip reading of 0.002 +/- 0.005 at cruise, or a
slightly negative one, enters as it is, carrying its (small) information;
dropping or log-transforming such readings biases RCI upward by 10-20 % on firm
soil and grass. Two filters run side by side (scalar RLS,
:mod:`terratrac.estimation.rls`), both fed the accepted samples:

* ``A`` (forgetting ``forgetting``, 0.93 as in the paper) is the reference of
  the outlier test: a sample whose own ln RCI (eq. 9) lies further from A's
  than ``outlier_sigma`` times the running innovation scale, in standard
  deviations of both, is rejected (a spike). ``change_samples`` rejections in a
  row mean the terrain itself has changed: both filters restart from the
  current sample;
* ``C`` (``slow_forgetting``) gives the output (``A`` when ``slow_forgetting``
  is None, the paper's single filter).

Braking samples are kept out: a slip below ``-gate_sigma`` standard deviations,
and, where the body speed is given, a body decelerating faster than
``braking_decel_mps2`` (gentle braking slips the wheels backwards by less than
the slip noise, and the regression, which assumes driving, would take them with
the wrong sign). The outlier test is made only where the slip that A predicts
from the sinkage is clear of the slip noise, so which samples are tested does
not depend on the slip noise itself.

The variance of the output is the sandwich form of the weighted least squares
estimate, scaled by the running innovation scale (so a wrong noise setting
widens the interval rather than making it over-confident); the interval of
ln RCI is ``ln(theta)/5 +/- z sigma_theta / (5 theta)`` and maps through the
monotone chain RCI -> Bn -> mu_p, S_p to the other intervals. The output holds
the last estimate whose signal-to-noise ratio theta / sigma_theta is at least
``min_snr``: while cruising on firm ground the data say little, and the
estimate from the last excitation stands.

All gates depend on the past of ``A`` only, never on the outputs, so the batch
path vectorizes every gate and runs the recursions themselves in one compiled
pass (:func:`_fold_kernel`, numba) that repeats the streaming object's
floating-point operations: the streaming object and the batch path compute the
same numbers.
"""

from __future__ import annotations

import functools
import importlib
import math
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any, NamedTuple, TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike

from terratrac.estimation.rls import (
    EMPTY_INFORMATION,
    PAPER_FORGETTING,
    RecursiveLeastSquares,
    check_forgetting,
)
from terratrac.models._array import FloatArray, as_float
from terratrac.models.brixius import mobility_number
from terratrac.models.protocols import (
    BrixiusTraction,
    SinkageInversion,
    TractionModel,
    WilloughbyInversion,
)
from terratrac.models.slip import STANDSTILL_MPS, slip_ratio, slip_ratio_scalar
from terratrac.robot import Robot

REASONS: tuple[str, ...] = (
    "ok",
    "warming_up",
    "gap_reset",
    "time_invalid",
    "time_not_increasing",
    "input_nonfinite",
    "standstill",
    "slip_out_of_range",
    "braking",
    "sinkage_below_noise",
    "load_invalid",
    "stuck_sensor",
    "outlier",
)
"""Why a sample was or was not used, by code (the ``reason`` output column)."""

(
    OK,
    WARMING_UP,
    GAP_RESET,
    TIME_INVALID,
    TIME_NOT_INCREASING,
    INPUT_NONFINITE,
    STANDSTILL,
    SLIP_OUT_OF_RANGE,
    BRAKING,
    SINKAGE_BELOW_NOISE,
    LOAD_INVALID,
    STUCK_SENSOR,
    OUTLIER,
) = range(len(REASONS))

_SCALE_PRIOR = 5.0  # pseudo-samples of unit normalised innovation the scale starts from


@dataclass(frozen=True, slots=True)
class EstimatorConfig:
    """Settings of the online estimator.

    Attributes
    ----------
    forgetting
        Forgetting factor of the fast filters (paper: 0.93).
    slow_forgetting
        Forgetting factor of the slow filter used while the terrain is steady;
        ``None`` gives the paper's single filter.
    slip_noise
        Standard deviation of a measured slip [-] (used with a ``slip`` input).
    body_speed_noise_mps, wheel_speed_noise_radps
        Standard deviations of the speed sensors [m/s], [rad/s] (used when the
        slip is computed from the speeds).
    sinkage_noise_rel, sinkage_noise_m
        Relative [-] and absolute [m] standard deviation of the sinkage sensor,
        combined as ``sqrt(abs^2 + (rel z)^2)``.
    gate_sigma
        A slip below ``-gate_sigma`` standard deviations of its noise is braking
        (not used); a sinkage below ``-gate_sigma`` absolute standard deviations
        (or not positive, with relative noise only) is a fault. Readings between
        those and zero are noise around a small true value and are used.
    outlier_sigma
        Rejection threshold on the normalised innovation.
    scale_forgetting
        Forgetting factor of the running innovation scale.
    gap_reset_s
        A time gap longer than this [s] resets the filters.
    stuck_samples
        A used input repeated bit for bit this many times in a row counts as a
        stuck sensor (0 disables the check).
    warmup_samples
        Accepted samples after a (re)start before the estimate is ``valid``.
    braking_decel_mps2
        A body decelerating faster than this [m/s^2] (over the last
        ``decel_window_samples`` samples of the body speed, when it is given)
        is braking: its wheels slip backwards, by less than the slip noise when
        it brakes gently, and such samples are not used. The default is three
        standard deviations of a 0.1 s difference of a 0.01 m/s speed sensor,
        so noise alone flags almost no sample.
    decel_window_samples
        Samples over which the deceleration is measured (>= 1).
    change_samples
        This many consecutive rejected samples mean the terrain has changed:
        the filters restart from the current sample.
    min_snr
        The output estimate is updated only while theta / sigma_theta (theta =
        RCI^5) is at least this; otherwise the last such estimate is held.
    confidence
        Level of the reported intervals.
    standstill_mps
        Speed below which eq. 1 is undefined [m/s].
    """

    forgetting: float = PAPER_FORGETTING
    slow_forgetting: float | None = 0.995
    slip_noise: float = 0.005
    body_speed_noise_mps: float = 0.01
    wheel_speed_noise_radps: float = 0.01
    sinkage_noise_rel: float = 0.05
    sinkage_noise_m: float = 0.0
    gate_sigma: float = 3.0
    outlier_sigma: float = 5.0
    scale_forgetting: float = 0.99
    gap_reset_s: float = 0.5
    stuck_samples: int = 10
    warmup_samples: int = 3
    min_snr: float = 3.0
    change_samples: int = 8
    braking_decel_mps2: float = 0.4
    decel_window_samples: int = 10
    confidence: float = 0.95
    standstill_mps: float = STANDSTILL_MPS

    def __post_init__(self) -> None:
        check_forgetting(self.forgetting, "forgetting")
        check_forgetting(self.scale_forgetting, "scale_forgetting")
        if self.slow_forgetting is not None:
            check_forgetting(self.slow_forgetting, "slow_forgetting")
        positive = (
            "slip_noise",
            "gate_sigma",
            "outlier_sigma",
            "gap_reset_s",
            "min_snr",
        )
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                msg = f"{name} must be > 0, got {value}"
                raise ValueError(msg)
        non_negative = (
            "body_speed_noise_mps",
            "wheel_speed_noise_radps",
            "sinkage_noise_rel",
            "sinkage_noise_m",
            "standstill_mps",
        )
        for name in non_negative:
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                msg = f"{name} must be >= 0, got {value}"
                raise ValueError(msg)
        if self.body_speed_noise_mps == 0 and self.wheel_speed_noise_radps == 0:
            msg = "body_speed_noise_mps and wheel_speed_noise_radps cannot both be 0"
            raise ValueError(msg)
        if not 0 < self.confidence < 1:
            msg = f"confidence must be in (0, 1), got {self.confidence}"
            raise ValueError(msg)
        if not (math.isfinite(self.braking_decel_mps2) and self.braking_decel_mps2 > 0):
            msg = f"braking_decel_mps2 must be > 0, got {self.braking_decel_mps2}"
            raise ValueError(msg)
        if self.decel_window_samples < 1:
            msg = f"decel_window_samples must be >= 1, got {self.decel_window_samples}"
            raise ValueError(msg)
        if self.change_samples < 1:
            msg = f"change_samples must be >= 1, got {self.change_samples}"
            raise ValueError(msg)
        if self.stuck_samples < 0 or self.warmup_samples < 1:
            msg = "stuck_samples must be >= 0 and warmup_samples >= 1"
            raise ValueError(msg)


class Estimate(NamedTuple):
    """One estimate, the output of :meth:`OnlineEstimator.update` (units in the names).

    ``*_lo`` / ``*_hi`` bound the ``confidence`` interval. Fields are NaN while
    ``valid`` is False and no estimate exists yet.
    """

    time_s: float
    slip: float
    rci_raw_kpa: float
    rci_kpa: float
    rci_kpa_lo: float
    rci_kpa_hi: float
    mobility_number: float
    mobility_number_lo: float
    mobility_number_hi: float
    mu_peak: float
    mu_peak_lo: float
    mu_peak_hi: float
    slip_peak: float
    slip_peak_lo: float
    slip_peak_hi: float
    mu_peak_braking: float
    slip_peak_braking: float
    max_traction_kn: float
    max_traction_kn_lo: float
    max_traction_kn_hi: float
    min_traction_kn: float
    valid: bool
    used: bool
    reason: str


ESTIMATE_COLUMNS: tuple[str, ...] = Estimate._fields
"""Column names of an estimate table, in order."""

_new_estimate = tuple.__new__  # Estimate from a tuple without the Python-level __new__
_NAN18 = (math.nan,) * 18


@dataclass(frozen=True, slots=True)
class EstimateTable:
    """Per-sample estimates over a whole log (columns as in :class:`Estimate`).

    Attributes
    ----------
    columns
        Column name -> array (float64; ``valid``/``used`` bool; ``reason`` str).
    reason_code
        The ``reason`` column as indices into :data:`REASONS` (int8), for
        writers that store it as a categorical column.
    """

    columns: dict[str, np.ndarray]
    reason_code: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.columns["time_s"])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def to_pandas(self) -> Any:
        """Return the table as a :class:`pandas.DataFrame` (pandas imported lazily)."""
        import pandas as pd  # type: ignore[import-untyped]

        return pd.DataFrame(self.columns)

    def rows(self) -> Iterator[Estimate]:
        """Iterate the rows as :class:`Estimate` tuples."""
        for i in range(len(self)):
            yield Estimate(*(self.columns[c][i].item() for c in ESTIMATE_COLUMNS))


@dataclass(slots=True)
class _Filters:
    """State of the fast and slow RLS filters, the innovation scale and the output hold."""

    a: RecursiveLeastSquares  # fast, the paper's forgetting; reference of the outlier test
    c: RecursiveLeastSquares | None  # slow
    q_a: float = 0.0  # sandwich sum lambda^(2(k-i)) a_i phi_i^2 Var(e_i) of A (interval)
    q_c: float = 0.0
    scale_sum: float = _SCALE_PRIOR  # forgotten sum of accepted normalised squared innovations
    scale_count: float = _SCALE_PRIOR
    accepted: int = 0
    rejects: int = 0  # consecutive rejected samples (a run of them is a terrain change)
    theta: float = math.nan  # held output ln RCI
    sigma: float = math.nan  # held output standard deviation of ln RCI


@dataclass(slots=True)
class _InputState:
    """Raw-input history (time order, stuck-sensor runs) that survives resets."""

    t_last: float = -math.inf
    last: list[float] = field(default_factory=lambda: [math.nan] * 3)
    runs: list[int] = field(default_factory=lambda: [0] * 3)
    # the last decel_window_samples (time, body speed) pairs, oldest first
    speeds: deque[tuple[float, float]] = field(default_factory=deque)


class OnlineEstimator:
    """Streaming traction estimator: one sample in, one :class:`Estimate` out.

    Every sample, informative or not, advances the filters by one step of
    forgetting; a sample that carries no information (or is rejected) only
    forgets, which leaves the estimate where it was.

    Parameters
    ----------
    robot
        The robot: tire geometry, coefficients, rolling radius, static load.
    config
        Estimator settings.
    traction_model
        Bn -> traction peak (default: exact peak of the robot's Brixius set).
    sinkage_model
        Sinkage inversion (default: Willoughby, one pass).

    Examples
    --------
    >>> from terratrac.robot import load_robot
    >>> est = OnlineEstimator(load_robot("default"))
    >>> e = est.update(0.01, sinkage_m=0.0153, slip=0.1)
    >>> round(e.rci_kpa)
    200
    """

    def __init__(
        self,
        robot: Robot,
        config: EstimatorConfig | None = None,
        *,
        traction_model: TractionModel | None = None,
        sinkage_model: SinkageInversion | None = None,
    ) -> None:
        self.robot = robot
        self.config = cfg = config or EstimatorConfig()
        tire = robot.tire
        self.traction_model: TractionModel = traction_model or BrixiusTraction(tire.coefficients)
        self.sinkage_model: SinkageInversion = sinkage_model or WilloughbyInversion(
            tire.width_m, tire.diameter_m, tire.section_height_m, tire.deflection_m
        )
        self._bn_per_rci_kn = float(
            mobility_number(
                1.0, tire.width_m, tire.diameter_m, 1.0, tire.section_height_m, tire.deflection_m
            )
        )
        self._z = NormalDist().inv_cdf(0.5 + cfg.confidence / 2)
        self._speed_noise = math.hypot(
            cfg.body_speed_noise_mps, robot.radius_m * cfg.wheel_speed_noise_radps
        )
        self._outlier2 = cfg.outlier_sigma**2
        # bound once: the streaming hot path calls these for every sample
        self._log_rci_scalar = self.sinkage_model.log_rci_scalar
        self._regressor_scalar = self.sinkage_model.regressor_scalar
        self._peak_scalar = self.traction_model.peak_scalar
        rel2 = cfg.sinkage_noise_rel * cfg.sinkage_noise_rel
        self._var_rel = rel2 / (1.0 + rel2)  # as _sinkage_var
        self._var_abs = cfg.sinkage_noise_m * cfg.sinkage_noise_m
        self._power = float(self.sinkage_model.exponent)
        ds, dz = self.sinkage_model.sensitivities()
        self._ds2, self._dz2 = ds * ds, dz * dz
        self._gate2 = cfg.gate_sigma**2
        self._change_run = cfg.change_samples
        # a sinkage at or below this reading is a fault: -gate sigma with absolute
        # noise, 0 with relative noise only
        self._z_floor = -cfg.gate_sigma * cfg.sinkage_noise_m
        self._inputs = _InputState()
        self._inputs.speeds.extend([(math.nan, math.nan)] * cfg.decel_window_samples)
        self._filters = self._new_filters()

    # -- state ---------------------------------------------------------------
    def _new_filters(self) -> _Filters:
        cfg = self.config
        slow = None if cfg.slow_forgetting is None else RecursiveLeastSquares(cfg.slow_forgetting)
        return _Filters(a=RecursiveLeastSquares(cfg.forgetting), c=slow)

    def reset(self) -> None:
        """Forget the terrain (the input history for time order is kept)."""
        self._filters = self._new_filters()

    # -- streaming -----------------------------------------------------------
    def update(
        self,
        time_s: float,
        sinkage_m: float,
        *,
        body_speed_mps: float | None = None,
        wheel_speed_radps: float | None = None,
        slip: float | None = None,
        wheel_load_kn: float | None = None,
    ) -> Estimate:
        """Fold in one sample and return the estimate after it.

        Parameters
        ----------
        time_s
            Sample time [s], strictly increasing.
        sinkage_m
            Measured sinkage z [m].
        body_speed_mps, wheel_speed_radps
            Body speed [m/s] and wheel angular speed [rad/s]; used for the slip
            (eq. 1) when ``slip`` is None.
        slip
            Measured slip ratio [-]; takes precedence over the speeds.
        wheel_load_kn
            Wheel load [kN]; None uses the robot's static load.

        Returns
        -------
        Estimate
            The estimate, its interval, validity and the reason code.
        """
        cfg = self.config
        inp = self._inputs
        t = float(time_s)
        z = float(sinkage_m)
        reset = False
        code = OK
        if not math.isfinite(t):
            code = TIME_INVALID
        elif t <= inp.t_last:
            code = TIME_NOT_INCREASING
        else:
            reset = t - inp.t_last > cfg.gap_reset_s and inp.t_last > -math.inf
            inp.t_last = t
        if reset:
            self.reset()
        radius = self.robot.radius_m
        if slip is None:
            v = math.nan if body_speed_mps is None else float(body_speed_mps)
            om = math.nan if wheel_speed_radps is None else float(wheel_speed_radps)
            s = slip_ratio_scalar(v, om, radius, cfg.standstill_mps)
            finite = math.isfinite(v) and math.isfinite(om) and math.isfinite(z)
            stuck = self._stuck(z, v, om)
            denom = max(abs(v), abs(om * radius))
            sig_s = self._speed_noise / denom if denom > 0.0 else math.inf
        else:
            s = float(slip)
            finite = math.isfinite(s) and math.isfinite(z)
            stuck = self._stuck(z, s, math.nan)
            sig_s = cfg.slip_noise
            denom = math.nan
            v = math.nan if body_speed_mps is None else float(body_speed_mps)
        speeds = inp.speeds
        t_old, v_old = speeds.popleft()
        speeds.append((t, v))
        decel = t - t_old > 0.0 and (v - v_old) < -cfg.braking_decel_mps2 * (t - t_old)
        load = self.robot.wheel_load_kn
        load_ok = True
        if wheel_load_kn is not None:
            w_in = float(wheel_load_kn)
            load_ok = math.isfinite(w_in) and w_in > 0
            if load_ok:
                load = w_in
        var_z = self._var_abs + self._var_rel * (z * z)  # _sinkage_var, inline
        if code == OK:
            if not finite:
                code = INPUT_NONFINITE
            elif math.isnan(s):  # slip from speeds undefined: standstill or wheel against travel
                code = SLIP_OUT_OF_RANGE if denom >= cfg.standstill_mps else STANDSTILL
            elif s > 1.0 or s < -1.0:
                code = SLIP_OUT_OF_RANGE
            elif s < -cfg.gate_sigma * sig_s or decel:
                code = BRAKING
            elif not z > self._z_floor:
                code = SINKAGE_BELOW_NOISE
            elif not load_ok:
                code = LOAD_INVALID
            elif stuck:
                code = STUCK_SENSOR
        x = math.nan
        x_var = 0.0
        phi = phi_sq = phi_var = 0.0
        noise_s = sig_s * sig_s
        if code == OK:
            if s != 0.0 and z > 0.0:
                x = self._log_rci_scalar(s, z, load)
            if not math.isnan(x) and z * z > self._gate2 * var_z:
                # sinkage part of Var(ln RCI) of this sample alone (the outlier test)
                x_var = self._dz2 * var_z / (z * z)
            phi, phi_sq, phi_var = self._regressor_scalar(z, load, var_z)
        accept = self._fold(
            s, phi, phi_sq / noise_s if code == OK else 0.0, phi_var, noise_s, x, x_var
        )
        used = code == OK
        if used and not accept:
            code = OUTLIER
        if code == OK and reset:
            code = GAP_RESET
        f = self._filters
        valid = f.accepted >= cfg.warmup_samples and not math.isnan(f.theta)
        if code == OK and not valid:
            code = WARMING_UP
        return self._emit(t, s, x, load, valid, used, code)

    def _stuck(self, v0: float, v1: float, v2: float) -> bool:
        inp = self._inputs
        last = inp.last
        runs = inp.runs
        # run_i = run_i + 1 on a bit-for-bit repeat of channel i, else 0
        r0 = runs[0] + 1 if v0 == last[0] else 0
        r1 = runs[1] + 1 if v1 == last[1] else 0
        r2 = runs[2] + 1 if v2 == last[2] else 0
        runs[0], runs[1], runs[2] = r0, r1, r2
        last[0], last[1], last[2] = v0, v1, v2
        n = self.config.stuck_samples
        return bool(n) and (r0 >= n or r1 >= n or r2 >= n)

    def _fold(
        self,
        y: float,
        phi: float,
        d: float,
        phi_var: float,
        noise_y: float,
        x: float,
        x_var: float,
    ) -> bool:
        """One step of all filters: outlier test against A, update A, scale, B, C.

        ``y`` is the slip, ``phi`` its regressor, ``d = phi^2 / noise_y`` the
        sample's bias-compensated information (0 for a sample not used),
        ``phi_var`` the regressor's variance and ``noise_y`` the slip variance.
        The outlier test compares the sample's own ln RCI ``x`` with filter A's,
        where both A's predicted slip (``theta_A phi``, free of the slip noise, so
        the choice of the tested samples does not depend on it) and the sinkage
        are clear of their noise; ``x_var`` is the sinkage part of the sample's
        ln RCI variance (0: no test).
        Returns True when an informative sample was accepted.
        """
        f = self._filters
        a = f.a
        lam_s = self.config.scale_forgetting
        s_sum = f.scale_sum
        s_cnt = f.scale_count
        accept = False
        tested = False
        change = False
        n = 0.0
        q = 0.0
        if d > 0.0:
            n = phi * y / noise_y  # a phi y, a = 1 / noise_y
            accept = True
            th_a = a.theta
            s_pred = th_a * phi  # slip A predicts from the sinkage: no slip noise in it
            if (
                x_var > 0.0
                and th_a > 0.0
                and s_pred * s_pred > self._gate2 * noise_y
                and a.P * EMPTY_INFORMATION <= 1.0
            ):
                # normalised squared innovation in ln RCI: the sample against A's prior
                power = self._power
                e = x - math.log(th_a) / power
                v = self._ds2 * noise_y / (s_pred * s_pred) + x_var
                q = e * e / (v + a.P / (power * power * th_a * th_a))
                accept = q <= self._outlier2 * (s_sum / s_cnt)
                tested = True
                if accept:
                    f.rejects = 0
                else:
                    f.rejects += 1
                    if f.rejects >= self._change_run:  # the terrain changed: start afresh
                        change = accept = True
        if tested and accept and not change:
            s_sum = lam_s * s_sum + q
            s_cnt = lam_s * s_cnt + 1.0
        else:
            s_sum = lam_s * s_sum
            s_cnt = lam_s * s_cnt
        f.scale_sum = s_sum
        f.scale_count = s_cnt
        c = f.c
        if change:
            a.reset()
            f.q_a = 0.0
            f.rejects = 0
            if c is not None:
                c.reset()
                f.q_c = 0.0
        na = da = 0.0
        if accept:
            na, da = n, d
        a.update_moments(na, da)
        lam = a.forgetting
        # sandwich term a^2 phi^2 Var(e), Var(e) at the filter's updated estimate
        qa = da * (noise_y + a.theta * a.theta * phi_var) / noise_y if accept else 0.0
        f.q_a = q_a = lam * lam * f.q_a + qa
        theta = a.theta
        p_a = a.P
        var = s_sum / s_cnt * q_a * p_a * p_a
        if c is not None:
            c.update_moments(na, da)
            lam_c = c.forgetting
            qa = da * (noise_y + c.theta * c.theta * phi_var) / noise_y if accept else 0.0
            f.q_c = q_c = lam_c * lam_c * f.q_c + qa
            theta = c.theta
            p_c = c.P
            var = s_sum / s_cnt * q_c * p_c * p_c
        if accept:
            f.accepted += 1
        sd = math.sqrt(var)
        if theta > 0.0 and theta >= self.config.min_snr * sd:
            power = self._power
            f.theta = math.log(theta) / power
            f.sigma = sd / (power * theta)
        return accept

    def _emit(
        self, t: float, s: float, x: float, load: float, valid: bool, used: bool, code: int
    ) -> Estimate:
        f = self._filters
        if not valid:
            return _new_estimate(Estimate, (t, s, math.exp(x), *_NAN18, False, used, REASONS[code]))
        theta = f.theta
        half = self._z * f.sigma
        rci = math.exp(theta)
        rci_lo = math.exp(theta - half)
        rci_hi = math.exp(theta + half)
        k = self._bn_per_rci_kn / load
        bn, bn_lo, bn_hi = rci * k, rci_lo * k, rci_hi * k
        peak = self._peak_scalar
        mu, sp = peak(bn)
        mu_lo, sp_lo = peak(bn_lo)
        mu_hi, sp_hi = peak(bn_hi)
        return _new_estimate(
            Estimate,
            (
                t,
                s,
                math.exp(x),
                rci,
                rci_lo,
                rci_hi,
                bn,
                bn_lo,
                bn_hi,
                mu,
                mu_lo,
                mu_hi,
                sp,
                sp_lo,
                sp_hi,
                -mu,
                -sp,
                mu * load,
                mu_lo * load,
                mu_hi * load,
                -mu * load,
                True,
                used,
                REASONS[code],
            ),
        )

    # -- batch ---------------------------------------------------------------
    def update_many(
        self,
        time_s: ArrayLike,
        sinkage_m: ArrayLike,
        *,
        body_speed_mps: ArrayLike | None = None,
        wheel_speed_radps: ArrayLike | None = None,
        slip: ArrayLike | None = None,
        wheel_load_kn: ArrayLike | None = None,
    ) -> EstimateTable:
        """Fold in a whole chunk of samples at once, continuing the current state.

        Gives the same estimates as calling :meth:`update` on every sample in
        turn (to round-off): the gates are vectorized, and the filters run in
        one compiled pass (:func:`_fold_kernel`, the same recursions as
        :meth:`_fold`). Chunks of one log may be passed one after another.

        Parameters
        ----------
        time_s, sinkage_m
            Sample times [s] and sinkages [m], equal length.
        body_speed_mps, wheel_speed_radps
            Speeds [m/s], [rad/s] for eq. 1, used when ``slip`` is None.
        slip
            Measured slip [-].
        wheel_load_kn
            Wheel load [kN]; None uses the robot's static load.

        Returns
        -------
        EstimateTable
            One row per sample.
        """
        cfg = self.config
        t = as_float(time_s).ravel()
        n = t.size
        z = _column(sinkage_m, n, "sinkage_m")
        time_ok, gap = self._time_many(t)

        radius = self.robot.radius_m
        v: FloatArray | None = None
        om: FloatArray | None = None
        if slip is None:
            nan_col = np.full(n, np.nan)
            v = nan_col if body_speed_mps is None else _column(body_speed_mps, n, "body_speed_mps")
            om = (
                nan_col
                if wheel_speed_radps is None
                else _column(wheel_speed_radps, n, "wheel_speed_radps")
            )
            s = as_float(slip_ratio(v, om, radius, standstill_mps=cfg.standstill_mps))
            chans: tuple[FloatArray, ...] = (z, v, om)
            speed = np.maximum(np.abs(v), np.abs(om * radius))
            denom: FloatArray | None = speed
            with np.errstate(invalid="ignore", divide="ignore"):
                sig_s: Any = np.where(speed > 0.0, self._speed_noise / speed, np.inf)
        else:
            s = _column(slip, n, "slip")
            chans = (z, s)
            sig_s = cfg.slip_noise
            denom = None
        body = v if v is not None else None
        if body is None and body_speed_mps is not None:
            body = _column(body_speed_mps, n, "body_speed_mps")
        decel = self._decel_many(t, body, n)
        stuck = self._stuck_many(chans, n)
        static = self.robot.wheel_load_kn
        load: Any = static
        load_ok: Any = True
        if wheel_load_kn is not None:
            w_in = _column(wheel_load_kn, n, "wheel_load_kn")
            load_ok = np.isfinite(w_in) & (w_in > 0)
            load = np.where(load_ok, w_in, static)
        var_z = _sinkage_var(z, cfg.sinkage_noise_m, cfg.sinkage_noise_rel)
        with np.errstate(invalid="ignore"):
            # The gates of update(); a finite slip and sinkage are implied by the
            # range tests (NaN and inf fail them), the speeds are tested apart.
            good = s >= -cfg.gate_sigma * sig_s
            good &= ~decel
            good &= s <= 1.0
            good &= z > self._z_floor
            good &= z < np.inf
        if v is not None and om is not None:
            good &= np.isfinite(v)
            good &= np.isfinite(om)
        if time_ok is not None:
            good &= time_ok
        if load_ok is not True:
            good &= load_ok
        if stuck is not None:
            good &= ~stuck
        code = np.zeros(n, dtype=np.int8)
        ui = np.flatnonzero(good)
        if ui.size < n:
            bad = np.flatnonzero(~good)
            code[bad] = self._codes(
                bad, t, time_ok, s, v, om, sig_s, z, load_ok, stuck, denom, decel
            )
        noise_s = np.broadcast_to(np.multiply(sig_s, sig_s), (n,))
        with np.errstate(invalid="ignore", divide="ignore"):
            x = as_float(self.sinkage_model.log_rci(s, z, load))
            phi, phi_sq, phi_var = (
                np.broadcast_to(as_float(c), (n,)).copy()
                for c in self.sinkage_model.regressor(z, load, var_z)
            )
            d = phi_sq / noise_s
        if ui.size < n:
            d[~good] = 0.0
            x[~good] = np.nan
        rci3 = np.empty((3, n))  # ln RCI, then RCI, of the estimate and its interval
        valid = np.empty(n, dtype=bool)
        with np.errstate(invalid="ignore", divide="ignore"):
            test = (z * z > self._gate2 * var_z) & good & ~np.isnan(x)
            x_var = np.where(test, self._dz2 * var_z / (z * z), 0.0)
        self._fold_many(
            np.ascontiguousarray(x),
            x_var,
            s,
            phi,
            d,
            phi_var,
            noise_s,
            gap,
            code,
            rci3,
            valid,
        )
        return self._table(t, s, x, load, rci3, valid, good, code)

    def _time_many(self, t: FloatArray) -> tuple[np.ndarray | None, np.ndarray]:
        """Time-order checks of a chunk: (time_ok, or None when all are ok; gap resets)."""
        inp = self._inputs
        gap_s = self.config.gap_reset_s
        n = t.size
        gap = np.empty(n, dtype=bool)
        if n == 0:
            return None, gap
        d = np.diff(t)
        if t[0] > inp.t_last and math.isfinite(t[-1]) and bool((d > 0.0).all()):
            # strictly increasing and finite (the common case): prev_k = t_(k-1)
            gap[0] = inp.t_last > -math.inf and t[0] - inp.t_last > gap_s
            np.greater(d, gap_s, out=gap[1:])
            inp.t_last = float(t[-1])
            return None, gap
        finite_t = np.isfinite(t)
        tm = np.where(finite_t, t, -np.inf)
        prev = np.maximum.accumulate(np.concatenate(([inp.t_last], tm)))[:-1]
        time_ok = t > prev
        with np.errstate(invalid="ignore"):
            np.greater(t - prev, gap_s, out=gap)
        gap &= time_ok
        gap &= prev > -np.inf
        inp.t_last = float(max(inp.t_last, float(tm.max())))
        return time_ok, gap

    def _codes(
        self,
        idx: np.ndarray,
        t: FloatArray,
        time_ok: np.ndarray | None,
        s: FloatArray,
        v: FloatArray | None,
        om: FloatArray | None,
        sig_s: Any,
        z: FloatArray,
        load_ok: Any,
        stuck: np.ndarray | None,
        denom: FloatArray | None,
        decel: np.ndarray,
    ) -> np.ndarray:
        """Reason codes of the samples ``idx`` that fail a gate (the first failing gate)."""
        cfg = self.config
        si = s[idx]
        zi = z[idx]
        ssi = sig_s if np.ndim(sig_s) == 0 else sig_s[idx]
        finite = np.isfinite(zi)
        if v is None or om is None or denom is None:
            finite &= np.isfinite(si)
            nan_code: Any = INPUT_NONFINITE
        else:
            finite &= np.isfinite(v[idx]) & np.isfinite(om[idx])
            nan_code = np.where(denom[idx] >= cfg.standstill_mps, SLIP_OUT_OF_RANGE, STANDSTILL)
        lok = load_ok if np.ndim(load_ok) == 0 else load_ok[idx]
        no = np.zeros(idx.size, dtype=bool)
        with np.errstate(invalid="ignore"):
            return np.select(
                [
                    ~np.isfinite(t[idx]),
                    no if time_ok is None else ~time_ok[idx],
                    ~finite,
                    np.isnan(si),
                    (si > 1.0) | (si < -1.0),
                    (si < -cfg.gate_sigma * ssi) | decel[idx],
                    ~(zi > self._z_floor),
                    ~np.asarray(lok, dtype=bool),
                    no if stuck is None else stuck[idx],
                ],
                [
                    TIME_INVALID,
                    TIME_NOT_INCREASING,
                    INPUT_NONFINITE,
                    nan_code,
                    SLIP_OUT_OF_RANGE,
                    BRAKING,
                    SINKAGE_BELOW_NOISE,
                    LOAD_INVALID,
                    STUCK_SENSOR,
                ],
                OK,
            )

    def _decel_many(self, t: FloatArray, body: FloatArray | None, n: int) -> np.ndarray:
        """Vectorized deceleration gate of :meth:`update` (window carried across chunks)."""
        inp = self._inputs
        m = self.config.decel_window_samples
        speeds = inp.speeds
        v = np.full(n, np.nan) if body is None else body
        ext_t = np.concatenate(([p[0] for p in speeds], t))
        ext_v = np.concatenate(([p[1] for p in speeds], v))
        dt = ext_t[m:] - ext_t[:n]
        with np.errstate(invalid="ignore"):
            decel = (dt > 0.0) & (ext_v[m:] - ext_v[:n] < -self.config.braking_decel_mps2 * dt)
        speeds.clear()
        speeds.extend(zip(ext_t[-m:].tolist(), ext_v[-m:].tolist(), strict=True))
        return decel

    def _stuck_many(self, chans: tuple[FloatArray, ...], n: int) -> np.ndarray | None:
        """Vectorized :meth:`_stuck`: a used input repeated ``stuck_samples`` times.

        Returns the stuck mask, or None when no sample is stuck. Only the
        repeats are visited (a noisy sensor has almost none): the run of
        repeats ending at a sample is its distance to the start of its group
        of consecutive repeats, plus the run carried in from the last chunk.
        """
        inp = self._inputs
        n_stuck = self.config.stuck_samples
        stuck: np.ndarray | None = None
        if n == 0:
            return stuck
        same = np.empty(n, dtype=bool)
        for i in range(3):
            if i >= len(chans):  # a channel that is always NaN never repeats
                inp.last[i] = math.nan
                inp.runs[i] = 0
                continue
            c = chans[i]
            same[0] = c[0] == inp.last[i]
            np.equal(c[1:], c[:-1], out=same[1:])
            rep = np.flatnonzero(same)
            carried = inp.runs[i]
            inp.last[i] = float(c[-1])
            if rep.size == 0:
                inp.runs[i] = 0
                continue
            # run_k = run_(k-1) + 1 on a repeat, 0 otherwise (run_(-1) = carried)
            starts = np.flatnonzero(np.diff(rep) != 1) + 1
            group = np.zeros(rep.size, dtype=np.int64)
            group[starts] = starts
            np.maximum.accumulate(group, out=group)
            run = np.arange(1, rep.size + 1) - group
            if rep[0] == 0:
                first = starts[0] if starts.size else rep.size
                run[:first] += carried
            inp.runs[i] = int(run[-1]) if rep[-1] == n - 1 else 0
            if n_stuck:
                hit = rep[run >= n_stuck]
                if hit.size:
                    if stuck is None:
                        stuck = np.zeros(n, dtype=bool)
                    stuck[hit] = True
        return stuck

    def _fold_many(
        self,
        x: FloatArray,
        x_var: FloatArray,
        y: FloatArray,
        phi: FloatArray,
        d: FloatArray,
        phi_var: FloatArray,
        noise_y: FloatArray,
        gap: np.ndarray,
        code: np.ndarray,
        ln_rci_out: FloatArray,
        valid_out: np.ndarray,
    ) -> None:
        """:meth:`_fold` and the reason logic of :meth:`update` over a chunk, compiled.

        Packs the filter state into an array, runs :func:`_fold_kernel` and
        unpacks the state back, so streaming and batch calls can be mixed.
        """
        cfg = self.config
        f = self._filters
        c = f.c
        state = np.array(
            [
                f.a.theta,
                f.a.P,
                f.a.K,
                math.nan if c is None else c.theta,
                math.inf if c is None else c.P,
                0.0 if c is None else c.K,
                f.q_a,
                f.q_c,
                f.scale_sum,
                f.scale_count,
                float(f.accepted),
                float(f.rejects),
                f.theta,
                f.sigma,
            ]
        )
        _fold_kernel(
            x,
            x_var,
            np.ascontiguousarray(y),
            phi,
            d,
            phi_var,
            np.ascontiguousarray(noise_y),
            gap,
            code,
            state,
            cfg.forgetting,
            cfg.forgetting if cfg.slow_forgetting is None else cfg.slow_forgetting,
            c is not None,
            cfg.scale_forgetting,
            self._outlier2,
            cfg.warmup_samples,
            cfg.min_snr,
            self._change_run,
            self._power,
            self._ds2,
            self._gate2,
            self._z,
            ln_rci_out,
            valid_out,
        )
        st = state.tolist()
        f.a.theta, f.a.P, f.a.K = st[0:3]
        if c is not None:
            c.theta, c.P, c.K = st[3:6]
        f.q_a, f.q_c, f.scale_sum, f.scale_count = st[6:10]
        f.accepted = int(st[10])
        f.rejects = int(st[11])
        f.theta, f.sigma = st[12], st[13]

    def _table(
        self,
        t: FloatArray,
        s: FloatArray,
        x: FloatArray,
        load: Any,
        rci3: FloatArray,
        valid: np.ndarray,
        used: np.ndarray,
        code: np.ndarray,
    ) -> EstimateTable:
        with np.errstate(invalid="ignore", over="ignore"):
            # rci3 holds ln RCI and its interval bounds, NaN where the estimate is not valid
            np.exp(rci3, out=rci3)
            bn3 = rci3 * (self._bn_per_rci_kn / load)
            mu3, sp3 = (as_float(a) for a in self.traction_model.peak(bn3))
            trac3 = mu3 * load
            cols: dict[str, np.ndarray] = {
                "time_s": t,
                "slip": s,
                "rci_raw_kpa": np.exp(x, out=x),
                "rci_kpa": rci3[0],
                "rci_kpa_lo": rci3[1],
                "rci_kpa_hi": rci3[2],
                "mobility_number": bn3[0],
                "mobility_number_lo": bn3[1],
                "mobility_number_hi": bn3[2],
                "mu_peak": mu3[0],
                "mu_peak_lo": mu3[1],
                "mu_peak_hi": mu3[2],
                "slip_peak": sp3[0],
                "slip_peak_lo": sp3[1],
                "slip_peak_hi": sp3[2],
                "mu_peak_braking": -mu3[0],
                "slip_peak_braking": -sp3[0],
                "max_traction_kn": trac3[0],
                "max_traction_kn_lo": trac3[1],
                "max_traction_kn_hi": trac3[2],
                "min_traction_kn": -trac3[0],
                "valid": valid,
                "used": used,
                "reason": _REASON_OBJECTS[code],
            }
        return EstimateTable(cols, reason_code=code)


def _column(values: ArrayLike, n: int, name: str) -> FloatArray:
    arr = as_float(values).ravel()
    if arr.size != n:
        msg = f"column '{name}' has {arr.size} values, time_s has {n}"
        raise ValueError(msg)
    return arr


_REASON_OBJECTS = np.array(REASONS, dtype=object)
"""The reason strings as an object array: ``_REASON_OBJECTS[code]`` is the ``reason``
column at eight bytes a row, no string copied."""


def _sinkage_var(z: Any, noise_m: float, noise_rel: float) -> Any:
    """Return the variance of a sinkage reading ``z`` [m^2]: ``abs^2 + rel^2 z^2 / (1 + rel^2)``.

    With relative noise ``z = z_true (1 + rel e)``, ``E[z^2] = z_true^2 (1 + rel^2)``,
    so dividing by ``1 + rel^2`` makes ``rel^2 z^2`` an unbiased estimate of the
    variance at the true sinkage.
    """
    rel2 = noise_rel * noise_rel
    return noise_m * noise_m + (rel2 / (1.0 + rel2)) * (z * z)


F = TypeVar("F", bound=Callable[..., Any])


def _jit(fn: F) -> F:
    """Compile ``fn`` with numba on its first call (cached on disk), if numba is installed.

    numba is imported only then, so importing the estimator (the CLI) stays fast.
    Without numba ``fn`` runs as plain Python: the same results, about 1 us a sample.
    """
    compiled: list[Callable[..., Any]] = []

    @functools.wraps(fn)
    def call(*args: Any) -> Any:
        if not compiled:
            try:
                numba = importlib.import_module("numba")
            except ImportError:
                compiled.append(fn)
            else:
                compiled.append(numba.njit(cache=True, nogil=True)(fn))
        if compiled[0] is fn:
            with np.errstate(all="ignore"):  # NumPy scalars warn where floats do not
                return fn(*args)
        return compiled[0](*args)

    return cast(F, call)


@_jit
def _fold_kernel(
    x: FloatArray,
    x_var: FloatArray,
    y: FloatArray,
    phi: FloatArray,
    d: FloatArray,
    phi_var: FloatArray,
    noise_y: FloatArray,
    gap: np.ndarray,
    code: np.ndarray,
    state: FloatArray,
    lam: float,
    lam_c: float,
    has_c: bool,
    lam_s: float,
    outlier2: float,
    warmup: int,
    min_snr: float,
    change_run: int,
    power: float,
    ds2: float,
    gate2: float,
    z_conf: float,
    ln_rci_out: FloatArray,
    valid_out: np.ndarray,
) -> None:
    """Run the sequential part of :meth:`OnlineEstimator.update_many` over a chunk.

    Line for line the recursions of :meth:`OnlineEstimator._fold` (the
    :meth:`~terratrac.estimation.rls.RecursiveLeastSquares.update_moments` step
    of the fast and slow filters, the outlier test and change detection, the
    innovation scale, the fast/slow switch and the output hold) and the reason
    logic after it in :meth:`OnlineEstimator.update`, in the same
    floating-point order, so the streaming and batch paths agree. ``state``
    (theta, P, K of A and C; Q_A, Q_C; scale sum and count; accepted; rejection
    run; held ln RCI and its sigma) is read and written in place; ``gap`` marks
    the samples before which the filters restart; ``d`` is 0 for a sample not
    used. Writes the held ln RCI and its interval bounds (rows of
    ``ln_rci_out``, NaN where not valid), ``valid`` and the final ``code``.
    """
    a_th, a_p, a_k, c_th, c_p, c_k = state[0:6]
    q_a, q_c, s_sum, s_cnt, acc, rejects, th_hold, sd_hold = state[6:14]
    for i in range(y.size):
        if gap[i]:  # OnlineEstimator.reset()
            a_th, a_p, a_k = math.nan, math.inf, 0.0
            c_th, c_p, c_k = math.nan, math.inf, 0.0
            q_a = q_c = 0.0
            s_sum = s_cnt = _SCALE_PRIOR
            acc = 0.0
            rejects = 0.0
            th_hold = sd_hold = math.nan
        di = d[i]
        accept = False
        tested = False
        change = False
        ni = 0.0
        ny = 1.0
        pv = 0.0
        q = 0.0
        if di > 0.0:
            ny = noise_y[i]
            pv = phi_var[i]
            ni = phi[i] * y[i] / ny
            accept = True
            xv = x_var[i]
            s_pred = a_th * phi[i]  # slip A predicts from the sinkage: no slip noise in it
            if (
                xv > 0.0
                and a_th > 0.0
                and s_pred * s_pred > gate2 * ny
                and a_p * EMPTY_INFORMATION <= 1.0
            ):
                # normalised squared innovation in ln RCI: the sample against A's prior
                e = x[i] - math.log(a_th) / power
                v = ds2 * ny / (s_pred * s_pred) + xv
                q = e * e / (v + a_p / (power * power * a_th * a_th))
                accept = q <= outlier2 * (s_sum / s_cnt)
                tested = True
                if accept:
                    rejects = 0.0
                else:
                    rejects += 1.0
                    if rejects >= change_run:  # the terrain changed: start afresh
                        change = True
                        accept = True
        if tested and accept and not change:
            s_sum = lam_s * s_sum + q
            s_cnt = lam_s * s_cnt + 1.0
        else:
            s_sum = lam_s * s_sum
            s_cnt = lam_s * s_cnt
        if change:
            a_th, a_p, a_k = math.nan, math.inf, 0.0
            q_a = 0.0
            rejects = 0.0
            if has_c:
                c_th, c_p, c_k = math.nan, math.inf, 0.0
                q_c = 0.0
        na = da = 0.0
        if accept:
            na, da = ni, di
        # A: fast (RecursiveLeastSquares.update_moments)
        if da <= 0.0:
            a_k = 0.0
            a_p = a_p / lam
        elif math.inf == a_p:
            a_k = 1.0
            a_th = na / da
            a_p = 1.0 / da
        else:
            p = a_p
            g = 1.0 / (lam + da * p)
            a_p = p * g
            a_k = da * a_p
            a_th = a_th + a_p * (na - da * a_th)
        # sandwich term a^2 phi^2 Var(e), Var(e) at the filter's updated estimate
        qa = da * (ny + a_th * a_th * pv) / ny if accept else 0.0
        q_a = lam * lam * q_a + qa
        theta = a_th
        var = s_sum / s_cnt * q_a * a_p * a_p
        if has_c:  # C: slow forgetting
            if da <= 0.0:
                c_k = 0.0
                c_p = c_p / lam_c
            elif math.inf == c_p:
                c_k = 1.0
                c_th = na / da
                c_p = 1.0 / da
            else:
                p = c_p
                g = 1.0 / (lam_c + da * p)
                c_p = p * g
                c_k = da * c_p
                c_th = c_th + c_p * (na - da * c_th)
            qa = da * (ny + c_th * c_th * pv) / ny if accept else 0.0
            q_c = lam_c * lam_c * q_c + qa
            theta = c_th
            var = s_sum / s_cnt * q_c * c_p * c_p
        if accept:
            acc += 1.0
        sd = math.sqrt(var)
        if theta > 0.0 and theta >= min_snr * sd:
            th_hold = math.log(theta) / power
            sd_hold = sd / (power * theta)
        valid = acc >= warmup and not math.isnan(th_hold)
        valid_out[i] = valid
        if valid:
            half = z_conf * sd_hold
            ln_rci_out[0, i] = th_hold
            ln_rci_out[1, i] = th_hold - half
            ln_rci_out[2, i] = th_hold + half
        else:
            ln_rci_out[0, i] = math.nan
            ln_rci_out[1, i] = math.nan
            ln_rci_out[2, i] = math.nan
        if code[i] == OK:
            if not accept:
                code[i] = OUTLIER
            elif gap[i]:
                code[i] = GAP_RESET
            elif not valid:
                code[i] = WARMING_UP
    state[0:6] = (a_th, a_p, a_k, c_th, c_p, c_k)
    state[6:14] = (q_a, q_c, s_sum, s_cnt, acc, rejects, th_hold, sd_hold)


def estimate_batch(
    robot: Robot,
    time_s: ArrayLike,
    sinkage_m: ArrayLike,
    *,
    body_speed_mps: ArrayLike | None = None,
    wheel_speed_radps: ArrayLike | None = None,
    slip: ArrayLike | None = None,
    wheel_load_kn: ArrayLike | None = None,
    config: EstimatorConfig | None = None,
) -> EstimateTable:
    """Estimate the traction peak at every sample of a whole log (procedural form).

    Equivalent to feeding every sample to a fresh :class:`OnlineEstimator`.

    Parameters
    ----------
    robot
        The robot.
    time_s, sinkage_m
        Sample times [s] and sinkages [m].
    body_speed_mps, wheel_speed_radps
        Speeds for eq. 1 (when ``slip`` is None).
    slip
        Measured slip [-].
    wheel_load_kn
        Wheel load [kN] (default: the static load).
    config
        Estimator settings.

    Returns
    -------
    EstimateTable
        One row per sample.
    """
    return OnlineEstimator(robot, config).update_many(
        time_s,
        sinkage_m,
        body_speed_mps=body_speed_mps,
        wheel_speed_radps=wheel_speed_radps,
        slip=slip,
        wheel_load_kn=wheel_load_kn,
    )


def summarize(table: EstimateTable) -> dict[str, Any]:
    """Summary of an estimate table: counts, reasons and the last valid estimate.

    Parameters
    ----------
    table
        The estimates.

    Returns
    -------
    dict
        ``samples``, ``valid_samples``, ``used_samples``, ``reasons`` (count per
        reason) and ``final`` (last valid estimate by column name, or None).
    """
    valid = np.asarray(table["valid"], dtype=bool)
    reasons, counts = np.unique(table["reason"], return_counts=True)
    final: dict[str, float] | None = None
    if valid.any():
        i = int(np.flatnonzero(valid)[-1])
        final = {
            c: float(table[c][i]) for c in ESTIMATE_COLUMNS if c not in ("valid", "used", "reason")
        }
    return {
        "samples": len(table),
        "valid_samples": int(valid.sum()),
        "used_samples": int(np.asarray(table["used"], dtype=bool).sum()),
        "reasons": {str(r): int(c) for r, c in zip(reasons, counts, strict=True)},
        "final": final,
    }


__all__ = [
    "ESTIMATE_COLUMNS",
    "REASONS",
    "Estimate",
    "EstimateTable",
    "EstimatorConfig",
    "OnlineEstimator",
    "estimate_batch",
    "summarize",
]
