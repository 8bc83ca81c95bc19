"""The online traction estimator: slip and sinkage in, traction peak out.

Pipeline per sample (paper Fig. 1, section III): slip S (eq. 1, or measured) and
sinkage z give ln RCI through the inverted Willoughby model (eq. 8/9); a
recursive least squares filter with forgetting smooths ln RCI; the smoothed RCI
and the wheel load W give the mobility number Bn (eq. 2), the exact traction
peak mu_p, S_p of eq. 5 and the traction envelope of eq. 17.

terratrac filters ln RCI rather than Bn: RCI is the property of the soil, while
Bn also moves with the wheel load (load transfer, eq. 12-13), and the noise of
ln RCI is close to additive and Gaussian (ln RCI = ln c + ln W + ln S / 5 -
3/5 ln z). Every sample carries an information weight, the inverse of its
ln RCI variance propagated from the sensor noise:

    Var(ln RCI) = (sigma_S / (5 S))^2 + (3 sigma_z / (5 z))^2,

so a sample with slip near its noise floor counts for little. Three filters run
side by side (all scalar RLS, :mod:`terratrac.estimation.rls`):

* ``A`` (forgetting ``forgetting``, 0.93 as in the paper) sees every informative
  sample and is the reference for the outlier test: a sample whose normalised
  innovation exceeds ``outlier_sigma`` times the running innovation scale is
  rejected (a spike);
* ``B`` (same forgetting) and ``C`` (``slow_forgetting``) see the accepted
  samples; the output is ``C`` (precise) while ``B`` and ``C`` agree within
  ``switch_sigma`` standard deviations of ``B``, and ``B`` (fast, the paper's
  filter) when they do not, i.e. right after the terrain changes.

All gates depend on the past of ``A`` only, never on the outputs, so the whole
estimator is a set of first-order linear recursions plus element-wise logic: the
streaming object and the batch path compute the same numbers (to round-off), the
batch path with ``scipy.signal.lfilter`` at tens of millions of samples a second.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from terratrac.estimation.rls import (
    PAPER_FORGETTING,
    RecursiveLeastSquares,
    check_forgetting,
    exponential_sum,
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
    "slip_below_noise",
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
    SLIP_BELOW_NOISE,
    SINKAGE_BELOW_NOISE,
    LOAD_INVALID,
    STUCK_SENSOR,
    OUTLIER,
) = range(len(REASONS))

_FIRST_FAULT = TIME_INVALID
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
        A sample is informative only when its slip and sinkage exceed this many
        standard deviations of their noise.
    outlier_sigma
        Rejection threshold on the normalised innovation.
    scale_forgetting
        Forgetting factor of the running innovation scale.
    switch_sigma
        The slow filter is used while it is within this many standard
        deviations of the fast one.
    gap_reset_s
        A time gap longer than this [s] resets the filters.
    stuck_samples
        A used input repeated bit for bit this many times in a row counts as a
        stuck sensor (0 disables the check).
    warmup_samples
        Accepted samples after a (re)start before the estimate is ``valid``.
    confidence
        Level of the reported intervals.
    standstill_mps
        Speed below which eq. 1 is undefined [m/s].
    """

    forgetting: float = PAPER_FORGETTING
    slow_forgetting: float | None = 0.99
    slip_noise: float = 0.005
    body_speed_noise_mps: float = 0.01
    wheel_speed_noise_radps: float = 0.01
    sinkage_noise_rel: float = 0.05
    sinkage_noise_m: float = 0.0
    gate_sigma: float = 3.0
    outlier_sigma: float = 5.0
    scale_forgetting: float = 0.99
    switch_sigma: float = 3.0
    gap_reset_s: float = 0.5
    stuck_samples: int = 10
    warmup_samples: int = 3
    confidence: float = 0.95
    standstill_mps: float = STANDSTILL_MPS

    def __post_init__(self) -> None:
        check_forgetting(self.forgetting, "forgetting")
        check_forgetting(self.scale_forgetting, "scale_forgetting")
        if self.slow_forgetting is not None:
            check_forgetting(self.slow_forgetting, "slow_forgetting")
        positive = ("slip_noise", "gate_sigma", "outlier_sigma", "switch_sigma", "gap_reset_s")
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
        if self.sinkage_noise_rel == 0 and self.sinkage_noise_m == 0:
            msg = "sinkage_noise_rel and sinkage_noise_m cannot both be 0"
            raise ValueError(msg)
        if self.body_speed_noise_mps == 0 and self.wheel_speed_noise_radps == 0:
            msg = "body_speed_noise_mps and wheel_speed_noise_radps cannot both be 0"
            raise ValueError(msg)
        if not 0 < self.confidence < 1:
            msg = f"confidence must be in (0, 1), got {self.confidence}"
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


@dataclass(frozen=True, slots=True)
class EstimateTable:
    """Per-sample estimates over a whole log (columns as in :class:`Estimate`).

    Attributes
    ----------
    columns
        Column name -> array (float64; ``valid``/``used`` bool; ``reason`` str).
    """

    columns: dict[str, np.ndarray]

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
    """State of the three RLS filters, the innovation scale and the output hold."""

    a: RecursiveLeastSquares
    b: RecursiveLeastSquares
    c: RecursiveLeastSquares | None
    q_b: float = 0.0  # sum of lambda^(2(k-i)) w_i of B (interval)
    q_c: float = 0.0
    scale_sum: float = _SCALE_PRIOR  # forgotten sum of clipped squared innovations
    scale_count: float = _SCALE_PRIOR
    accepted: int = 0
    theta: float = math.nan  # held output ln RCI
    sigma: float = math.nan  # held output standard deviation of ln RCI


@dataclass(slots=True)
class _InputState:
    """Raw-input history (time order, stuck-sensor runs) that survives resets."""

    t_last: float = -math.inf
    last: list[float] = field(default_factory=lambda: [math.nan] * 3)
    runs: list[int] = field(default_factory=lambda: [0] * 3)


class OnlineEstimator:
    """Streaming traction estimator: one sample in, one :class:`Estimate` out.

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
        self.config = config or EstimatorConfig()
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
        self._z = NormalDist().inv_cdf(0.5 + self.config.confidence / 2)
        self._inputs = _InputState()
        self._filters = self._new_filters()

    # -- state ---------------------------------------------------------------
    def _new_filters(self) -> _Filters:
        cfg = self.config
        slow = None if cfg.slow_forgetting is None else RecursiveLeastSquares(cfg.slow_forgetting)
        return _Filters(
            a=RecursiveLeastSquares(cfg.forgetting),
            b=RecursiveLeastSquares(cfg.forgetting),
            c=slow,
        )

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
        f = self._filters
        t = float(time_s)
        z = float(sinkage_m)
        reset = False
        code = OK
        if not math.isfinite(t):
            code = TIME_INVALID
        elif t <= inp.t_last:
            code = TIME_NOT_INCREASING
        else:
            if t - inp.t_last > cfg.gap_reset_s and inp.t_last > -math.inf:
                reset = True
            inp.t_last = t
        if reset:
            self.reset()
            f = self._filters
        if slip is None:
            v = math.nan if body_speed_mps is None else float(body_speed_mps)
            om = math.nan if wheel_speed_radps is None else float(wheel_speed_radps)
            radius = self.robot.radius_m
            s = slip_ratio_scalar(v, om, radius, cfg.standstill_mps)
            finite = math.isfinite(v) and math.isfinite(om) and math.isfinite(z)
            chan = (z, v, om)
            if finite and not math.isnan(s):
                sig_s = math.hypot(cfg.body_speed_noise_mps, radius * cfg.wheel_speed_noise_radps)
                sig_s /= max(abs(v), abs(om * radius))
            else:
                sig_s = math.nan
        else:
            s = float(slip)
            finite = math.isfinite(s) and math.isfinite(z)
            chan = (z, s, math.nan)
            sig_s = cfg.slip_noise
        stuck = self._stuck(chan)
        if wheel_load_kn is None:
            load = self.robot.wheel_load_kn
            load_ok = True
        else:
            load = float(wheel_load_kn)
            load_ok = math.isfinite(load) and load > 0
            if not load_ok:
                load = self.robot.wheel_load_kn
        sig_z = math.hypot(cfg.sinkage_noise_m, cfg.sinkage_noise_rel * z) if finite else math.nan
        if code == OK:
            if not finite:
                code = INPUT_NONFINITE
            elif math.isnan(s):  # slip from speeds undefined: standstill or wheel against travel
                moving = max(abs(chan[1]), abs(chan[2] * self.robot.radius_m)) >= cfg.standstill_mps
                code = SLIP_OUT_OF_RANGE if moving else STANDSTILL
            elif s > 1.0 or s < -1.0:
                code = SLIP_OUT_OF_RANGE
            elif s < 0.0:
                code = BRAKING
            elif s <= cfg.gate_sigma * sig_s:
                code = SLIP_BELOW_NOISE
            elif z <= cfg.gate_sigma * sig_z:
                code = SINKAGE_BELOW_NOISE
            elif not load_ok:
                code = LOAD_INVALID
            elif stuck:
                code = STUCK_SENSOR
        x = math.nan
        if code == OK:
            x = self.sinkage_model.log_rci_scalar(s, z, load)
            ds, dz = self.sinkage_model.sensitivities()
            w = 1.0 / ((ds * sig_s / s) ** 2 + (dz * sig_z / z) ** 2)
            code = self._fold(f, x, w)
        used = code in (OK, OUTLIER)
        if code == OK and reset:
            code = GAP_RESET
        valid = f.accepted >= cfg.warmup_samples and math.isfinite(f.theta)
        if code == OK and not valid:
            code = WARMING_UP
        return self._emit(t, s, x, load, valid, used, code)

    def _stuck(self, chan: tuple[float, float, float]) -> bool:
        inp = self._inputs
        n = self.config.stuck_samples
        stuck = False
        for i, value in enumerate(chan):
            if value == inp.last[i]:
                inp.runs[i] += 1
            else:
                inp.runs[i] = 0
            inp.last[i] = value
            if n and inp.runs[i] >= n:
                stuck = True
        return stuck

    def _fold(self, f: _Filters, x: float, w: float) -> int:
        """Outlier test against filter A, then update A, the scale, B and C."""
        cfg = self.config
        a = f.a
        s2_prior = f.scale_sum / f.scale_count
        if math.inf == a.P:
            q = 0.0
            accept = True
        else:
            q = (x - a.theta) ** 2 / (1.0 / w + a.P)  # normalised squared innovation
            accept = q <= cfg.outlier_sigma**2 * s2_prior
        a.update(x, w)
        lam_s = cfg.scale_forgetting
        f.scale_sum = lam_s * f.scale_sum + min(q, 2.0 * cfg.outlier_sigma**2)
        f.scale_count = lam_s * f.scale_count + 1.0
        s2 = f.scale_sum / f.scale_count
        wa = w if accept else 0.0
        f.b.update(x, wa)
        lam = cfg.forgetting
        f.q_b = lam * lam * f.q_b + wa
        theta_b = f.b.theta
        var_b = s2 * f.q_b * f.b.P * f.b.P
        theta, var = theta_b, var_b
        if f.c is not None:
            f.c.update(x, wa)
            lam_c = f.c.forgetting
            f.q_c = lam_c * lam_c * f.q_c + wa
            var_c = s2 * f.q_c * f.c.P * f.c.P
            if abs(theta_b - f.c.theta) <= cfg.switch_sigma * math.sqrt(var_b):
                theta, var = f.c.theta, var_c
        if accept:
            f.accepted += 1
        if not math.isnan(theta):
            f.theta = theta
            f.sigma = math.sqrt(var)
        return OK if accept else OUTLIER

    def _emit(
        self, t: float, s: float, x: float, load: float, valid: bool, used: bool, code: int
    ) -> Estimate:
        f = self._filters
        nan = math.nan
        if not valid:
            return Estimate._make((t, s, math.exp(x), *([nan] * 18), False, used, REASONS[code]))
        half = self._z * f.sigma
        rci = math.exp(f.theta)
        rci_lo = math.exp(f.theta - half)
        rci_hi = math.exp(f.theta + half)
        k = self._bn_per_rci_kn / load
        bn, bn_lo, bn_hi = rci * k, rci_lo * k, rci_hi * k
        peak = self.traction_model.peak_scalar
        mu, sp = peak(bn)
        mu_lo, sp_lo = peak(bn_lo)
        mu_hi, sp_hi = peak(bn_hi)
        return Estimate(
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
            valid=True,
            used=used,
            reason=REASONS[code],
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
        turn (to round-off), vectorized: the filters are first-order linear
        recursions run with ``scipy.signal.lfilter``. Chunks of one log may be
        passed one after another.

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
        inp = self._inputs
        t = as_float(time_s).ravel()
        n = t.size
        z = _column(sinkage_m, n, "sinkage_m")
        finite_t = np.isfinite(t)
        tm = np.where(finite_t, t, -np.inf)
        prev = np.maximum.accumulate(np.concatenate(([inp.t_last], tm)))[:-1]
        time_ok = finite_t & (t > prev)
        gap = time_ok & (t - prev > cfg.gap_reset_s) & (prev > -np.inf)
        if n:
            inp.t_last = float(max(inp.t_last, float(tm.max())))
        code = np.full(n, OK, dtype=np.int8)
        code[finite_t & ~time_ok] = TIME_NOT_INCREASING
        code[~finite_t] = TIME_INVALID

        radius = self.robot.radius_m
        nan_col = np.full(n, np.nan)
        if slip is None:
            v = nan_col if body_speed_mps is None else _column(body_speed_mps, n, "body_speed_mps")
            om = (
                nan_col
                if wheel_speed_radps is None
                else _column(wheel_speed_radps, n, "wheel_speed_radps")
            )
            s = as_float(slip_ratio(v, om, radius, standstill_mps=cfg.standstill_mps))
            finite = np.isfinite(v) & np.isfinite(om) & np.isfinite(z)
            chans = (z, v, om)
            denom = np.maximum(np.abs(v), np.abs(om * radius))
            with np.errstate(invalid="ignore", divide="ignore"):
                noise = math.hypot(cfg.body_speed_noise_mps, radius * cfg.wheel_speed_noise_radps)
                sig_s = noise / denom
            nan_code = np.where(denom >= cfg.standstill_mps, SLIP_OUT_OF_RANGE, STANDSTILL)
        else:
            s = _column(slip, n, "slip")
            finite = np.isfinite(s) & np.isfinite(z)
            chans = (z, s, nan_col)
            sig_s = np.full(n, cfg.slip_noise)
            nan_code = np.full(n, INPUT_NONFINITE)
        stuck = self._stuck_many(chans)
        static = self.robot.wheel_load_kn
        if wheel_load_kn is None:
            load = np.full(n, static)
            load_ok = np.ones(n, dtype=bool)
        else:
            w_in = _column(wheel_load_kn, n, "wheel_load_kn")
            load_ok = np.isfinite(w_in) & (w_in > 0)
            load = np.where(load_ok, w_in, static)
        sig_z = np.where(finite, np.hypot(cfg.sinkage_noise_m, cfg.sinkage_noise_rel * z), np.nan)
        with np.errstate(invalid="ignore"):
            gate = np.select(
                [
                    ~finite,
                    np.isnan(s),
                    (s > 1.0) | (s < -1.0),
                    s < 0.0,
                    s <= cfg.gate_sigma * sig_s,
                    z <= cfg.gate_sigma * sig_z,
                    ~load_ok,
                    stuck,
                ],
                [
                    INPUT_NONFINITE,
                    nan_code,
                    SLIP_OUT_OF_RANGE,
                    BRAKING,
                    SLIP_BELOW_NOISE,
                    SINKAGE_BELOW_NOISE,
                    LOAD_INVALID,
                    STUCK_SENSOR,
                ],
                OK,
            )
        code = np.where(code == OK, gate, code).astype(np.int8)
        informative = code == OK
        x = np.full(n, np.nan)
        w = np.zeros(n)
        if informative.any():
            ui = np.flatnonzero(informative)
            x[ui] = as_float(self.sinkage_model.log_rci(s[ui], z[ui], load[ui]))
            ds, dz = self.sinkage_model.sensitivities()
            w[ui] = 1.0 / ((ds * sig_s[ui] / s[ui]) ** 2 + (dz * sig_z[ui] / z[ui]) ** 2)

        theta = np.full(n, np.nan)
        sigma = np.full(n, np.nan)
        accepted = np.zeros(n, dtype=np.int64)
        bounds = [0, *np.flatnonzero(gap).tolist(), n]
        for start, stop in itertools.pairwise(bounds):
            if start == stop:
                continue
            if gap[start]:
                self.reset()
            self._fold_segment(start, stop, x, w, code, theta, sigma, accepted)

        used = (code == OK) | (code == OUTLIER)
        code[(code == OK) & gap] = GAP_RESET
        valid = (accepted >= cfg.warmup_samples) & np.isfinite(theta)
        code[(code == OK) & ~valid] = WARMING_UP
        return self._table(t, s, x, load, theta, sigma, valid, used, code)

    def _stuck_many(self, chans: tuple[FloatArray, FloatArray, FloatArray]) -> np.ndarray:
        inp = self._inputs
        n_stuck = self.config.stuck_samples
        n = chans[0].size
        pos = np.arange(n)
        stuck = np.zeros(n, dtype=bool)
        for i, c in enumerate(chans):
            if n == 0:
                break
            prev = np.concatenate(([inp.last[i]], c[:-1]))
            brk = np.where(c != prev, pos, -1)
            last_brk = np.maximum.accumulate(brk)
            run = np.where(last_brk >= 0, pos - last_brk, inp.runs[i] + pos + 1)
            if n_stuck:
                stuck |= run >= n_stuck
            inp.last[i] = float(c[-1])
            inp.runs[i] = int(run[-1])
        return stuck

    def _fold_segment(
        self,
        start: int,
        stop: int,
        x: FloatArray,
        w: FloatArray,
        code: np.ndarray,
        theta: FloatArray,
        sigma: FloatArray,
        accepted: np.ndarray,
    ) -> None:
        """Vectorized :meth:`_fold` over the informative samples of one segment."""
        cfg = self.config
        f = self._filters
        ui = np.flatnonzero(code[start:stop] == OK) + start
        theta0, sigma0, count0 = f.theta, f.sigma, f.accepted
        if ui.size:
            xs, ws = x[ui], w[ui]
            lam = cfg.forgetting
            ra0, na0 = _information(f.a)
            ra = exponential_sum(ws, lam, ra0)
            na = exponential_sum(ws * xs, lam, na0)
            ra_prior = np.concatenate(([ra0], ra[:-1]))
            with np.errstate(invalid="ignore", divide="ignore"):
                tha = na / ra
                tha_prior = np.concatenate(([f.a.theta], tha[:-1]))
                first = ra_prior == 0.0
                q = np.where(first, 0.0, (xs - tha_prior) ** 2 / (1.0 / ws + 1.0 / ra_prior))
            lam_s = cfg.scale_forgetting
            ss = exponential_sum(np.minimum(q, 2.0 * cfg.outlier_sigma**2), lam_s, f.scale_sum)
            sc = exponential_sum(np.ones_like(q), lam_s, f.scale_count)
            s2 = ss / sc
            s2_prior = np.concatenate(([f.scale_sum / f.scale_count], s2[:-1]))
            accept = first | (q <= cfg.outlier_sigma**2 * s2_prior)
            wa = np.where(accept, ws, 0.0)
            rb, th_b, q_b = _run_filter(f.b, xs, wa, f.q_b)
            var_b = s2 * q_b * (1.0 / rb) * (1.0 / rb)
            th, var = th_b, var_b
            if f.c is not None:
                rc, th_c, q_c = _run_filter(f.c, xs, wa, f.q_c)
                var_c = s2 * q_c * (1.0 / rc) * (1.0 / rc)
                use_c = np.abs(th_b - th_c) <= cfg.switch_sigma * np.sqrt(var_b)
                th = np.where(use_c, th_c, th_b)
                var = np.where(use_c, var_c, var_b)
                f.q_c = float(q_c[-1])
            f.q_b = float(q_b[-1])
            _set_information(f.a, float(ra[-1]), float(na[-1]))
            f.scale_sum, f.scale_count = float(ss[-1]), float(sc[-1])
            code[ui[~accept]] = OUTLIER
            counts = count0 + np.cumsum(accept)
            f.accepted = int(counts[-1])
            good = np.isfinite(th)
            hold = np.full(stop - start, -1)
            hold[ui[good] - start] = np.flatnonzero(good)
            hold = np.maximum.accumulate(hold)
            have = hold >= 0
            th_g, sd_g = th[good], np.sqrt(var[good])
            theta[start:stop] = np.where(
                have, th_g[np.maximum(hold, 0)] if good.any() else theta0, theta0
            )
            sigma[start:stop] = np.where(
                have, sd_g[np.maximum(hold, 0)] if good.any() else sigma0, sigma0
            )
            if good.any():
                f.theta, f.sigma = float(th_g[-1]), float(sd_g[-1])
            cnt = np.full(stop - start, -1)
            cnt[ui - start] = np.arange(ui.size)
            cnt = np.maximum.accumulate(cnt)
            accepted[start:stop] = np.where(cnt >= 0, counts[np.maximum(cnt, 0)], count0)
        else:
            theta[start:stop] = theta0
            sigma[start:stop] = sigma0
            accepted[start:stop] = count0

    def _table(
        self,
        t: FloatArray,
        s: FloatArray,
        x: FloatArray,
        load: FloatArray,
        theta: FloatArray,
        sigma: FloatArray,
        valid: np.ndarray,
        used: np.ndarray,
        code: np.ndarray,
    ) -> EstimateTable:
        half = self._z * sigma
        with np.errstate(invalid="ignore", over="ignore"):
            th = np.where(valid, theta, np.nan)
            rci = np.exp(th)
            rci_lo = np.exp(th - half)
            rci_hi = np.exp(th + half)
            k = self._bn_per_rci_kn / load
            bn, bn_lo, bn_hi = rci * k, rci_lo * k, rci_hi * k
            mu, sp = (as_float(a) for a in self.traction_model.peak(bn))
            mu_lo, sp_lo = (as_float(a) for a in self.traction_model.peak(bn_lo))
            mu_hi, sp_hi = (as_float(a) for a in self.traction_model.peak(bn_hi))
            cols: dict[str, np.ndarray] = {
                "time_s": t,
                "slip": s,
                "rci_raw_kpa": np.exp(x),
                "rci_kpa": rci,
                "rci_kpa_lo": rci_lo,
                "rci_kpa_hi": rci_hi,
                "mobility_number": bn,
                "mobility_number_lo": bn_lo,
                "mobility_number_hi": bn_hi,
                "mu_peak": mu,
                "mu_peak_lo": mu_lo,
                "mu_peak_hi": mu_hi,
                "slip_peak": sp,
                "slip_peak_lo": sp_lo,
                "slip_peak_hi": sp_hi,
                "mu_peak_braking": -mu,
                "slip_peak_braking": -sp,
                "max_traction_kn": mu * load,
                "max_traction_kn_lo": mu_lo * load,
                "max_traction_kn_hi": mu_hi * load,
                "min_traction_kn": -mu * load,
                "valid": valid,
                "used": used,
                "reason": np.asarray(REASONS)[code],
            }
        return EstimateTable(cols)


def _column(values: ArrayLike, n: int, name: str) -> FloatArray:
    arr = as_float(values).ravel()
    if arr.size != n:
        msg = f"column '{name}' has {arr.size} values, time_s has {n}"
        raise ValueError(msg)
    return arr


def _information(rls: RecursiveLeastSquares) -> tuple[float, float]:
    """(R, R theta) of a filter: the information form of (theta, P)."""
    if math.inf == rls.P or rls.theta != rls.theta:
        return 0.0, 0.0
    r = 1.0 / rls.P
    return r, r * rls.theta


def _set_information(rls: RecursiveLeastSquares, r: float, n: float) -> None:
    if r > 0.0:
        rls.P = 1.0 / r
        rls.theta = n / r
    else:
        rls.reset()


def _run_filter(
    rls: RecursiveLeastSquares, xs: FloatArray, ws: FloatArray, q0: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Run one filter over a segment in information form; update its state."""
    lam = rls.forgetting
    r0, n0 = _information(rls)
    r = exponential_sum(ws, lam, r0)
    nn = exponential_sum(ws * xs, lam, n0)
    q = exponential_sum(ws, lam * lam, q0)
    with np.errstate(invalid="ignore", divide="ignore"):
        th = nn / r
    _set_information(rls, float(r[-1]), float(nn[-1]))
    return r, th, q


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
