r"""The net-traction route, streaming: the body's force balance, each wheel's DP/W, the peak.

A log with the forward accelerometer (``imu_accel_x_mps2``, the specific force
``f_x = dV/dt + g sin(beta)``) and every logged wheel's torque (or motor current)
measures the net traction of its wheels without a soil model. The body's force
balance along its forward axis (eq. 10-11 with the wheels' torque balance,
eq. 16 in its physical form ``J dw/dt = T - r GT``):

.. math:: \sum_i n_i \frac{\kappa T_i - J \dot\omega_i}{r}
          - \sum_i n_i MR_i = m f_x - F_d, \qquad F_d = -k_d V|V|,

with ``n_i`` the robot's wheels that logged wheel i stands for (its axle's
wheels shared among the logged ones of that axle; every wheel when one axle
is logged) and ``kappa`` the torque scale (true over logged torque). The motion
resistance of each wheel is a small regression in its load and slip,
``MR_i = W_i (c_0 + c_1 |S_i|)`` (eq. 4 is of this form at a mobility number:
``c_0 = C_4 + C_5/Bn``, ``c_1 = C_6/sqrt(Bn)``). :class:`NetRoute` averages
the samples over blocks of ``net.block_s`` (the wheel's acceleration over a
block is its speed's change over the block, so the noise of a differentiated
speed does not enter), and fits ``theta = (kappa, c_0, c_1)`` to the blocks by
recursive least squares with forgetting (a Kalman filter of a constant with
the prior of :class:`~terratrac.estimation.settings.NetSettings`, its
residual noise learned). Each wheel's net traction ratio is then

.. math:: \frac{DP_i}{W_i} = \frac{\kappa T_i - J\dot\omega_i}{r W_i} - c_0 - c_1 S_i,

and its blocks are pooled into slip bins (:data:`NetSettings.slip_bin`) over
all wheels, each bin keeping the sums of ``(T/(r W), J dw/dt / (r W), S)``
and of their products, so that its mean DP/W and scatter follow the latest
``theta`` exactly; its standard error is that of the mean of an AR(1) stream, the
lag-1 autocorrelation of the bins' points pooled over the bins
(:meth:`NetRoute.points`). Every ``net.refit_s`` the peak is taken from the bins by
:func:`~terratrac.estimation.net_traction.net_traction_peak` (model-free with
``peak_observed`` once the slip has passed the peak on any wheel; otherwise the
Akaike-weighted peak of the curve families that peak below full slip and the
interval from the observed maximum to the honest extrapolation), and its
interval widened by what the bins cannot show.

What the balance identifies, and what it does not:

* **identified**: the torque scale ``kappa`` (from the accelerations and
  slopes, where ``m f_x`` moves the wheels' torques), the slope ``c_1`` (from
  changes of slip), and a mass error: with the loads logged on every wheel the
  balance's mass is their sum over ``g cos(beta)``; otherwise the loads come
  from the robot's mass by the load transfer (eq. 12-13) and a mass error
  scales the loads and ``m f_x`` alike, which ``kappa`` absorbs (DP/W is
  unchanged);
* **not identified**: an accelerometer offset ``b`` adds ``m b`` to every
  block, which the loads' sum ``m g cos(beta)`` makes indistinguishable from
  ``c_0`` on level ground; DP/W is off by ``b / g``, and the interval is widened
  by ``net.accel_bias_sd_mps2 / g`` (in quadrature with the parameters'
  covariance at the peak).

The route's output columns (:data:`NET_COLUMNS`) hold between refits;
:func:`fuse_net` puts the route into the fused estimate.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from statistics import NormalDist

import numpy as np
from numpy.typing import ArrayLike, NDArray

from terratrac.estimation import net_fusion, net_step
from terratrac.estimation.net_fusion import (
    HELD_OBSERVED,
    HELD_SIZE,
    HELD_VALID,
    MODEL_FIELDS,
    NET_FIELDS,
)
from terratrac.estimation.net_traction import (
    NetTractionPeak,
    SlipBins,
    bin_points,
    effective_sample_size,
    fit_binned,
    observed_of_bins,
    peak_of_bins,
    quadratic_apex,
    weighted_slope,
)
from terratrac.estimation.records import gather
from terratrac.estimation.settings import EstimatorConfig
from terratrac.models.arrays import FloatArray
from terratrac.models.axle import WHEEL_AXLE
from terratrac.models.drag import drag_factor_kg_per_m
from terratrac.robot import GRAVITY_MPS2, Robot

__all__ = [
    "APEX_HALF_WIDTH",
    "NET_COLUMNS",
    "NET_FLOAT_COLUMNS",
    "NetRoute",
    "apex_bins",
    "fill_gap",
    "fuse_net",
    "turned_over",
    "wheel_multiplicity",
]

NET_FLOAT_COLUMNS: tuple[str, ...] = (
    *NET_FIELDS,
    "torque_scale_net",
    "resistance_ratio_net",
    "resistance_slope_net",
)
"""The net route's float columns: its peak mu_p [-] and S_p [-] with their intervals,
the learned torque scale kappa [-] and motion resistance ``MR/W = c_0 + c_1 S``
(``resistance_ratio_net`` c_0 [-], ``resistance_slope_net`` c_1 [-])."""

NET_COLUMNS: tuple[str, ...] = (*NET_FLOAT_COLUMNS, "peak_observed", "valid_net")
"""The net route's columns: its floats, ``peak_observed`` (the slip has passed the
peak on some wheel: the peak is model-free) and ``valid_net`` (the route has an estimate)."""

APEX_HALF_WIDTH = 0.1
"""Half-width in slip of the bins about the largest one that smooth an observed peak
(:func:`fill_gap`) [-]: four bins of :data:`NetSettings.slip_bin` each side. 0.1 either
side of the peak the calibrated rig's DP/W is 3.5-4.4 % below it on Ding's two wheels and
6.5-14 % on the lugged KLS-1 one (its tables at the static wheel load): near enough the top
for a parabola, short of the skewed flanks."""


def wheel_multiplicity(positions: Sequence[str | None], wheels: int) -> tuple[float, ...]:
    """Return how many of the robot's wheels each logged wheel stands for in the balance.

    Parameters
    ----------
    positions
        The logged wheels (``"fl"``, ...; None for the one wheel of a one-wheel log).
    wheels
        The robot's wheels (two axles of ``wheels // 2``).

    Returns
    -------
    tuple of float
        Per logged wheel: its axle's wheels over the logged wheels of that axle
        when both axles are logged, else the robot's wheels over the logged ones.

    Examples
    --------
    >>> wheel_multiplicity(("fl", "fr", "rl", "rr"), 4)
    (1.0, 1.0, 1.0, 1.0)
    >>> wheel_multiplicity(("fl", "rl"), 4), wheel_multiplicity((None,), 4)
    ((2.0, 2.0), (4.0,))
    """
    axles = [None if p is None else WHEEL_AXLE[p] for p in positions]
    if None in axles or len(set(axles)) < 2:
        return tuple(wheels / len(positions) for _ in positions)
    per_axle = wheels // 2
    return tuple(per_axle / axles.count(a) for a in axles)


class NetRoute:
    """The streaming net-traction route of one drive log (module docstring).

    The per-sample recursion (the blocks, the balance's least squares, the slip
    bins) runs in the compiled kernels of :mod:`terratrac.estimation.net_step`
    over this object's records; the peak's refit, when the kernel says it is
    due, runs here.

    Parameters
    ----------
    robot
        The robot (mass, radius, wheel inertia, drag; its wheels per axle).
    config
        Estimator settings (``net`` and ``confidence``; ``filter.gap_reset_s``
        ends a block at a time gap).
    positions
        The logged wheels, in the order of the inputs.
    loads_logged
        Whether every wheel of the robot is logged with its load: the balance's
        mass is then the loads' sum over ``g cos(beta)``.
    """

    def __init__(
        self,
        robot: Robot,
        config: EstimatorConfig,
        positions: Sequence[str | None],
        *,
        loads_logged: bool = False,
    ) -> None:
        self.robot = robot
        self.settings = net = config.net
        self.positions = tuple(positions)
        self._count = np.asarray(wheel_multiplicity(self.positions, robot.wheels))
        self._n = len(self.positions)
        self._z = NormalDist().inv_cdf(0.5 + config.confidence / 2.0)
        self._bins = math.ceil(1.0 / net.slip_bin - 1e-9)
        par = np.zeros(net_step.PAR_SIZE)
        par[net_step.P_RADIUS] = robot.radius_m
        par[net_step.P_MIN_SPEED] = net.min_speed_mps
        par[net_step.P_GAP] = config.filter.gap_reset_s
        par[net_step.P_BLOCK] = net.block_s
        par[net_step.P_LAMBDA] = math.exp(-net.block_s / net.memory_s)
        par[net_step.P_INERTIA] = robot.wheel_inertia_kgm2
        par[net_step.P_DRAG] = drag_factor_kg_per_m(
            robot.drag_coefficient, robot.frontal_area_m2, robot.air_density_kgpm3
        )
        par[net_step.P_MASS] = robot.mass_kg
        par[net_step.P_LOADS_LOGGED] = 1.0 if loads_logged else 0.0
        par[net_step.P_STATIC_N] = robot.wheel_load_kn * 1000.0
        par[net_step.P_STEADY_SLIP] = net.steady_slip
        par[net_step.P_LOAD_BAND] = net.load_band
        par[net_step.P_SLIP_BIN] = net.slip_bin
        par[net_step.P_REFIT_S] = net.refit_s
        par[net_step.P_REFIT_GROWTH] = net.refit_growth
        par[net_step.P_MIN_BLOCKS] = net.min_blocks
        self._par = par
        self.reset()

    def reset(self) -> None:
        """Forget the balance, the bins and the peak."""
        net = self.settings
        self.theta = np.array([1.0, net.resistance_prior, net.resistance_slope_prior])
        self.cov = np.diag(
            [net.torque_scale_sd**2, net.resistance_sd**2, net.resistance_slope_sd**2]
        )
        state = np.zeros(net_step.STATE_SIZE)
        state[net_step.REF_T] = math.nan
        state[net_step.LAST_T] = math.nan
        state[net_step.NOISE_VAR] = net.force_noise_n**2
        state[net_step.REFIT_T] = -math.inf
        self._state = state
        self._wheel = np.full((self._n, net_step.WHEEL_SIZE), math.nan)
        self._level = np.full((3, 3 + 2 * self._n), math.nan)
        net_step.clear_block(state, self._wheel, self._level)
        self._weight = np.zeros(self._bins)
        self._sums = np.zeros((self._bins, net_step.SUMS_SIZE))
        self._moments = np.zeros((self._bins, net_step.MOMENTS_ROWS, 3))
        self.peak: NetTractionPeak | None = None
        self._sys_sd = math.nan
        self._held = np.empty(HELD_SIZE)
        self._hold_row(self._empty_row())
        self._lay_out()

    def _lay_out(self) -> None:
        """Lay every record in one buffer, each kept as its view there (a streamed step's)."""
        self._buffer, self._layout, views = gather([*self._records(), self._held])
        for name, view in zip((*_RECORDS, "_held"), views, strict=True):
            setattr(self, name, view)
        self._recs = self._records()

    def __setstate__(self, state: dict[str, object]) -> None:
        """Restore a copy (``copy.deepcopy``, pickle): its records in a buffer of its own again.

        A copy's records are copies of the original's, no longer views of one buffer.
        """
        self.__dict__.update(state)
        self._lay_out()

    @property
    def blocks(self) -> int:
        """Blocks folded into the balance."""
        return int(self._state[net_step.BLOCKS])

    @property
    def row(self) -> dict[str, float | bool]:
        """The route's columns after the last sample (:data:`NET_COLUMNS`), held between refits.

        Do not change it: it is the row of every sample until the next refit.
        """
        return self._row

    @property
    def stream_buffer(self) -> tuple[FloatArray, NDArray[np.int64]]:
        """Every record in one buffer and its layout (:func:`~terratrac.estimation.records.gather`).

        The kernels' records in :meth:`_records`' order, then the held peak: the
        row's :data:`~terratrac.estimation.net_fusion.NET_FIELDS`, ``peak_observed``
        and ``valid_net`` as floats, for the fused peak of a compiled streamed step
        (:func:`~terratrac.estimation.log_step.step_log`). A new buffer after :meth:`reset`.
        """
        return self._buffer, self._layout

    def _hold_row(self, row: dict[str, float | bool]) -> None:
        """Hold ``row`` as the route's columns, and its peak as the held record."""
        self._row = row
        held = self._held
        for i, name in enumerate(NET_FIELDS):
            held[i] = row[name]
        held[HELD_OBSERVED] = 1.0 if row["peak_observed"] else 0.0
        held[HELD_VALID] = 1.0 if row["valid_net"] else 0.0

    def _records(self) -> tuple[FloatArray, ...]:
        """Return the kernels' records, in the order they follow the inputs (:data:`_RECORDS`)."""
        return tuple(getattr(self, name) for name in _RECORDS)

    # -- one sample -------------------------------------------------------------------
    def update(
        self,
        time_s: float,
        body_speed_mps: float,
        accel_x_mps2: float,
        pitch_deg: float,
        omega: FloatArray,
        torque_nm: FloatArray,
        slip: FloatArray,
        load_kn: FloatArray,
    ) -> dict[str, float | bool]:
        """Fold in one sample and return the route's columns after it (:data:`NET_COLUMNS`).

        Parameters
        ----------
        time_s
            Sample time [s].
        body_speed_mps
            Body speed V [m/s] (the slips of eq. 1 where none is measured, the drag).
        accel_x_mps2
            Forward specific force f_x [m/s^2] (the accelerometer).
        pitch_deg
            Pitch beta [deg, nose up] (NaN: level), for the mass from the loads.
        omega, torque_nm, slip, load_kn
            Per logged wheel: speed [rad/s], torque [N m], measured slip [-] (NaN:
            from the speeds, eq. 1) and load [kN].

        Returns
        -------
        dict
            Column -> value, held between refits.
        """
        return self.step(
            float(time_s),
            float(body_speed_mps),
            float(accel_x_mps2),
            float(pitch_deg),
            *(_vector(a) for a in (omega, torque_nm, slip, load_kn)),
        )

    def step(self, *inputs: float | FloatArray) -> dict[str, float | bool]:
        """:meth:`update` of inputs already in the kernel's types.

        Parameters
        ----------
        *inputs
            :meth:`update`'s, its four scalars as floats and its four per-wheel
            inputs as contiguous float64 vectors.

        Returns
        -------
        dict
            Column -> value, held between refits (do not change it).
        """
        kernel: Callable[..., int] = net_step.step_kernel()
        code = kernel(*inputs, *self._recs)
        self.refit(float(inputs[0]), code)
        return self._row

    # -- the peak -----------------------------------------------------------------------
    def points(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Return the bins' (slip, mean DP/W, standard error) at the current ``theta``.

        A bin's points are blocks of a stream (a wheel's consecutive blocks at
        one slip, the axle's wheels at one block), not independent samples:
        its standard error is that of the mean of an AR(1) series of its weight,
        ``sqrt(var / n_eff)`` (:func:`~terratrac.estimation.net_traction.effective_sample_size`),
        with the lag-1 autocorrelation :meth:`autocorrelation` of the bins. Both
        are those of the points' residuals about the bin's own line in slip
        (DP/W less ``beta (S - S_bar)``, ``beta`` the bin's regression of DP/W on
        S): within a bin the curve's slope moves DP/W with the slip, which moves
        slowly, and that is neither noise about the curve at the bin's mean slip
        nor its autocorrelation.

        Returns
        -------
        tuple of numpy.ndarray
            Per non-empty bin: its mean slip [-], mean net traction ratio DP/W [-]
            and that mean's standard error [-].
        """
        keep = self._weight > 0.5
        w = self._weight[keep]
        mean = self._sums[keep, :3] / w[:, None]
        second = self._moments[keep, :3] / w[:, None, None]
        cov = second - np.einsum("bi,bj->bij", mean, mean)
        kappa, c0, c1 = (float(v) for v in self.theta)
        v = np.array([kappa, -1.0, -c1])
        ratio = mean @ v - c0
        slip_var = cov[:, 2, 2]
        spread = slip_var > 0.0
        beta = np.divide(cov[:, 2] @ v, slip_var, out=np.zeros(w.size), where=spread)
        resid = v - beta[:, None] * np.array([0.0, 0.0, 1.0])  # d(residual)/du, per bin
        raw = np.einsum("bi,bij,bj->b", resid, cov, resid)
        var = np.maximum(raw, self.settings.point_sd**2)
        n_eff = effective_sample_size(w, self.autocorrelation(keep, mean, raw, resid))
        return mean[:, 2], ratio, np.sqrt(var / n_eff)

    def autocorrelation(
        self, keep: NDArray[np.bool_], mean: FloatArray, var: FloatArray, v: FloatArray
    ) -> float:
        """Return the lag-1 autocorrelation of the bins' DP/W points, pooled over the bins [-].

        Each bin's lag-1 autocovariance about its mean, ``v^T (sum u_k u_{k-1}^T /
        pairs - mean mean^T) v`` over its lag pairs (a point and the one that
        entered the bin before it, :func:`~terratrac.estimation.net_step.add_to_bins`),
        pooled over the bins as ``sum pairs acov / sum pairs var`` (0 without pairs).

        Parameters
        ----------
        keep
            The non-empty bins.
        mean, var
            Their mean ``u`` and the variance of their points' residuals [-].
        v
            Per bin, the residual's gradient in ``u`` (:meth:`points`), shape ``(bins, 3)``.

        Returns
        -------
        float
            The pooled autocorrelation [-] (not clipped).
        """
        pairs = self._sums[keep, net_step.B_PAIRS]
        has = pairs > 0.0
        if not has.any():
            return 0.0
        p, m = pairs[has], mean[has]
        lagged = self._moments[keep, net_step.M_LAG :][has] / p[:, None, None]
        lag_cov = lagged - np.einsum("bi,bj->bij", m, m)
        acov = np.einsum("bi,bij,bj->b", v[has], lag_cov, v[has])
        total = float(p @ var[has])
        return float(p @ acov) / total if total > 0.0 else 0.0

    def systematic_sd(self, slip: float) -> float:
        """Return the sd of DP/W at ``slip`` [-] that no bin shows: the balance's and the offset's.

        The parameters' covariance along ``d(DP/W)/d theta = (T/(rW), -1, -S)`` at
        the bin of ``slip``, and the accelerometer offset the balance cannot tell
        from the motion resistance (``net.accel_bias_sd_mps2 / g``).
        """
        keep = np.flatnonzero(self._weight > 0.5)
        j = keep[np.argmin(np.abs(self._sums[keep, 2] / self._weight[keep] - slip))]
        drive = self._sums[j, 0] / self._weight[j]
        grad = np.array([drive, -1.0, -slip])
        bias = self.settings.accel_bias_sd_mps2 / GRAVITY_MPS2
        return math.sqrt(max(float(grad @ self.cov @ grad), 0.0) + bias**2)

    def refit(self, t: float, code: int) -> None:
        """Refit the peak at ``t`` where the kernel says it is due (``net_step.refit_code``).

        Parameters
        ----------
        t
            Time of the sample after which the kernel returned ``code`` [s].
        code
            What the kernel said: ``net_step.NOT_DUE``, ``DUE`` or ``ASK``.
        """
        if code == net_step.NOT_DUE:
            return
        state = self._state
        if code == net_step.ASK and not (
            state[net_step.FRESH] >= self.settings.refit_growth * float(self._weight.sum())
        ):
            return
        state[net_step.REFIT_T] = t
        state[net_step.FRESH] = 0.0
        state[net_step.NEW_BIN] = 0.0
        bins = bin_points(*self.points())
        peak = peak_of_bins(bins, z=self._z)
        if not peak.peak_observed and turned_over(
            bins.slip, bins.mean, bins.se, self._z, self.settings.turnover_window
        ):
            peak = replace(observed_of_bins(bins, self._z), peak_observed=True)
        if peak.peak_observed:
            peak = fill_gap(peak, bins, self._z)
        sys_sd = self.systematic_sd(peak.slip_peak)
        self.peak = peak
        self._sys_sd = sys_sd
        self._hold_row(self._peak_row(peak, sys_sd))

    def _peak_row(self, peak: NetTractionPeak, sys_sd: float) -> dict[str, float | bool]:
        """Return the route's columns for a peak, its interval widened by ``sys_sd``."""
        wide = self._z * sys_sd
        lo = peak.mu_peak - math.hypot(peak.mu_peak - peak.mu_peak_lo, wide)
        hi = peak.mu_peak + math.hypot(peak.mu_peak_hi - peak.mu_peak, wide)
        kappa, c0, c1 = (float(v) for v in self.theta)
        return {
            "mu_peak_net": peak.mu_peak,
            "mu_peak_net_lo": lo,
            "mu_peak_net_hi": hi,
            "slip_peak_net": peak.slip_peak,
            "slip_peak_net_lo": peak.slip_peak_lo,
            "slip_peak_net_hi": peak.slip_peak_hi,
            "torque_scale_net": kappa,
            "resistance_ratio_net": c0,
            "resistance_slope_net": c1,
            "peak_observed": peak.peak_observed,
            "valid_net": True,
        }

    @staticmethod
    def _empty_row() -> dict[str, float | bool]:
        row: dict[str, float | bool] = dict.fromkeys(NET_FLOAT_COLUMNS, math.nan)
        row["peak_observed"] = False
        row["valid_net"] = False
        return row

    # -- a chunk ------------------------------------------------------------------------
    def update_many(
        self,
        time_s: FloatArray,
        body_speed_mps: FloatArray,
        accel_x_mps2: FloatArray,
        pitch_deg: FloatArray,
        omega: FloatArray,
        torque_nm: FloatArray,
        slip: FloatArray,
        load_kn: FloatArray,
    ) -> dict[str, np.ndarray]:
        """Fold in a chunk (per-wheel inputs ``(n, wheels)``) and return its columns.

        The same steps as :meth:`update` sample by sample: the compiled loop
        (:func:`~terratrac.estimation.net_step.net_run`) runs the recursion and
        stops at each sample after which the peak's refit is due.

        Returns
        -------
        dict
            Column of :data:`NET_COLUMNS` -> array of the chunk's length.
        """
        n = time_s.size
        out: dict[str, np.ndarray] = {name: np.empty(n) for name in NET_FLOAT_COLUMNS}
        out["peak_observed"] = np.empty(n, dtype=bool)
        out["valid_net"] = np.empty(n, dtype=bool)
        inputs = (
            *(_vector(a) for a in (time_s, body_speed_mps, accel_x_mps2, pitch_deg)),
            *(_matrix(a, self._n) for a in (omega, torque_nm, slip, load_kn)),
        )
        run = net_step.run_kernel()
        start = 0
        while start < n:
            i, code = run(*inputs, start, *self._recs)
            self._hold(out, start, i)
            if i < n:
                self.refit(float(time_s[i]), code)
                self._hold(out, i, i + 1)
            start = i + 1
        return out

    def _hold(self, out: dict[str, np.ndarray], a: int, b: int) -> None:
        """Write the held row into rows ``a:b`` of the chunk's columns."""
        for name, value in self._row.items():
            out[name][a:b] = value


_RECORDS = (
    "_state",
    "theta",
    "cov",
    "_wheel",
    "_level",
    "_weight",
    "_sums",
    "_moments",
    "_count",
    "_par",
)
"""The attributes of :class:`NetRoute` that the kernels take after their inputs, in order."""


def _vector(values: ArrayLike) -> FloatArray:
    """Return ``values`` as a contiguous float64 vector (the kernels' inputs)."""
    return np.ascontiguousarray(values, dtype=np.float64).reshape(-1)


def _matrix(values: ArrayLike, wheels: int) -> FloatArray:
    """Return per-wheel inputs as a contiguous float64 ``(samples, wheels)`` matrix."""
    return np.ascontiguousarray(values, dtype=np.float64).reshape(-1, wheels)


def turned_over(
    slip: FloatArray, ratio: FloatArray, se: FloatArray, z: float, window: float
) -> bool:
    """Whether the bins show the curve risen to its maximum and no longer rising there.

    The local test beside :func:`~terratrac.estimation.net_traction.observed_peak`'s
    (which needs bins significantly below the maximum on both sides of it): past
    the peak a probe's curve is nearly flat, and the bins past the maximum may
    not fall significantly below it. The peak counts as observed when

    1. a bin below the maximum's slip is significantly lower than the maximum
       (``m_i + z se_i < m_top - z se_top``: the curve has risen),
    2. some bin lies past the maximum's slip (the largest mean on the last
       bin, the deepest slip held, is no maximum: the curve may go on rising
       beyond it, as the published Ding soil's does to S 0.82 past a probe's
       0.6, where it is still 2-10 % short of its peak), and
    3. the bins within ``window`` below the maximum's slip and every bin past
       it have a weighted least-squares slope that is not significantly
       positive (``slope - z se <= 0``: not rising at the maximum).

    Parameters
    ----------
    slip, ratio, se
        The bins' slips [-] (ascending), mean DP/W and standard errors [-].
    z
        Half-width of the tests in standard errors.
    window
        Slip range below the maximum of the slope test [-].

    Returns
    -------
    bool
        True when all three hold.
    """
    top = int(np.argmax(ratio))
    floor = ratio[top] - z * se[top]
    risen = bool(np.any(ratio[:top] + z * se[:top] < floor))
    near = slip >= slip[top] - window
    if not risen or top == slip.size - 1 or int(np.unique(slip[near]).size) < 2:
        return False
    slope, slope_se = weighted_slope(slip[near], ratio[near], se[near])
    return slope - z * slope_se <= 0.0


def fill_gap(peak: NetTractionPeak, bins: SlipBins, z: float) -> NetTractionPeak:
    """Return an observed peak smoothed over the bins about its maximum, gaps filled.

    The largest of the bins' noisy means is a rough maximum, and the bins that
    may hold the maximum (:func:`~terratrac.estimation.net_traction.observed_peak`)
    say nothing of the slips between them and their neighbours without a bin (a
    probe's ramp that passes them too fast for a steady point). So:

    * the slip interval reaches out to the neighbouring bins below and above;
      where eq. 5 fitted to every bin (:func:`~terratrac.estimation.net_traction.fit_binned`,
      ``"brixius"``) peaks in that interval, the upper bound of mu_p is the larger
      of the bins' and the fit's ``mu_p + z se``;
    * mu_p and S_p are the apex of the weighted parabola
      (:func:`~terratrac.estimation.net_traction.quadratic_apex`) through the bins
      within :data:`APEX_HALF_WIDTH` in slip of the largest one, and on a side
      with none of them, the nearest bin on that side (across a gap). Where the
      parabola is concave with its apex inside those bins' slips, the intervals
      of mu_p and S_p then span the apex too (mu_p its ``+- z se``). Otherwise
      mu_p stays the largest bin's, and S_p is eq. 5's maximum clipped into the
      slip interval.

    A local fit, not eq. 5's maximum: on a soil outside eq. 5's family (a
    Bekker-Wong curve, flat at its top and falling slower than it rose) eq. 5
    misfits the bins (reduced chi2 50-100 on the rig's calibrated soils, 7-12 on
    eq. 5's own drives) and its maximum overshoots the curve by 10-17 %, while
    the parabola only assumes a smooth maximum; kept to the top's own slips, the
    skewed flanks do not pull its apex (through every bin of the slip interval,
    the apex read S_p 0.05-0.08 too high on the rig's calibrated soils).

    ``peak_observed`` stays True.

    Parameters
    ----------
    peak
        The observed peak of the bins.
    bins
        The bins (:func:`~terratrac.estimation.net_traction.bin_points`): slips,
        mean DP/W and standard errors [-], ascending in slip.
    z
        Half-width of the fit's interval in standard errors.

    Returns
    -------
    NetTractionPeak
        ``peak`` with its slip and mu_p smoothed and its slip interval filled in.
    """
    slip, ratio, se = bins.slip, bins.mean, bins.se
    below = slip[slip < peak.slip_peak_lo]
    above = slip[slip > peak.slip_peak_hi]
    lo = float(below.max()) if below.size else peak.slip_peak_lo
    hi = float(above.min()) if above.size else peak.slip_peak_hi
    out = replace(peak, slip_peak_lo=lo, slip_peak_hi=hi)
    if slip.size < 2:
        return out
    fit = fit_binned("brixius", bins)
    out = replace(out, slip_peak=min(max(fit.slip_peak, lo), hi))
    if lo <= fit.slip_peak <= hi:
        out = replace(out, mu_peak_hi=max(peak.mu_peak_hi, fit.mu_peak + z * fit.mu_peak_se))
    near = apex_bins(slip, peak.slip_peak)
    apex = quadratic_apex(slip[near], ratio[near], se[near])
    if apex is None or not slip[near].min() <= apex[0] <= slip[near].max():
        return out
    s_p, mu, mu_se = apex
    return replace(
        out,
        mu_peak=mu,
        mu_peak_lo=min(out.mu_peak_lo, mu - z * mu_se),
        mu_peak_hi=max(out.mu_peak_hi, mu + z * mu_se),
        slip_peak=s_p,
        slip_peak_lo=min(lo, s_p),
        slip_peak_hi=max(hi, s_p),
    )


def apex_bins(slip: FloatArray, top_slip: float) -> NDArray[np.bool_]:
    """Return which bins the parabola of :func:`fill_gap` goes through.

    Parameters
    ----------
    slip
        The bins' slips [-], ascending.
    top_slip
        The slip of the largest bin [-].

    Returns
    -------
    numpy.ndarray of bool
        The bins within :data:`APEX_HALF_WIDTH` of ``top_slip``, and on a side
        (below or above it) with none of them, the nearest bin on that side.
    """
    near = np.abs(slip - top_slip) <= APEX_HALF_WIDTH
    below = slip < top_slip
    above = slip > top_slip
    if below.any() and not (near & below).any():
        near[np.flatnonzero(below)[-1]] = True
    if above.any() and not (near & above).any():
        near[np.flatnonzero(above)[0]] = True
    return near


def fuse_net(
    columns: Mapping[str, np.ndarray],
    net: Mapping[str, np.ndarray],
    load_kn: FloatArray | float,
) -> dict[str, np.ndarray]:
    """Return the fused columns that the net route changes, where it and the model agree or not.

    Where the model routes' estimate is valid and the net route has one:

    * the net route's peak is observed: its peak is the fused one (a
      measurement of the curve wins over the models);
    * it is extrapolated and the two intervals of mu_p overlap: the model's
      mu_p (S_p) clipped into the net interval, the interval their intersection;
    * they do not overlap: the net route's point, the interval the span of both,
      and ``model_mismatch`` raised (the models and the balance contradict each other).

    ``max_traction_kn`` and its bounds follow mu_p at the load ``load_kn`` [kN].
    Each row is :func:`~terratrac.estimation.net_fusion.fused_peak`, in the compiled
    loop :func:`~terratrac.estimation.net_fusion.fuse_rows` (a streamed sample calls
    the plain function on its floats).

    Parameters
    ----------
    columns
        The model routes' columns (``mu_peak``, ``slip_peak``, their bounds,
        ``valid``, ``model_mismatch``).
    net
        The net route's columns (:data:`NET_COLUMNS`).
    load_kn
        The load of the fused columns' envelope [kN] (per row or one).

    Returns
    -------
    dict
        ``mu_peak``, ``slip_peak`` and their bounds, ``max_traction_kn`` and its
        bounds, ``model_mismatch``: new arrays.
    """
    valid = _flags(columns["valid"])
    n = valid.size
    out = np.empty((len(MODEL_FIELDS), n))
    mismatch = np.empty(n, dtype=bool)
    net_fusion.rows_kernel()(
        valid,
        _flags(columns["model_mismatch"]),
        _flags(net["valid_net"]),
        _flags(net["peak_observed"]),
        np.array([columns[name] for name in MODEL_FIELDS], dtype=np.float64).reshape(-1, n),
        np.array([net[name] for name in NET_FIELDS], dtype=np.float64).reshape(-1, n),
        np.ascontiguousarray(np.broadcast_to(np.asarray(load_kn, dtype=np.float64), (n,))),
        out,
        mismatch,
    )
    fused = dict(zip(MODEL_FIELDS, out, strict=True))
    fused["model_mismatch"] = mismatch
    return fused


def _flags(values: ArrayLike) -> NDArray[np.bool_]:
    """Return ``values`` as a contiguous boolean vector (the fusion kernel's flags)."""
    return np.ascontiguousarray(values, dtype=bool).reshape(-1)
