"""The soil learned from a drive: a Gaussian process in ln RCI about a log-normal prior.

``terratrac soil-map`` turns the estimates of a drive (``terratrac estimate``: an RCI
and its 95 % interval at each position) into the soil's RCI over a DEM's grid. The
field is ln RCI, a Gaussian process whose mean is the prior's ln-space mean and whose
covariance is a Matérn 3/2 of the prior's ln-space variance s0^2 and correlation length
l (:func:`covariance`), ``s0^2 (1 + sqrt(3) h / l) exp(-sqrt(3) h / l)`` at a distance
h: simple kriging. Far from the drive (beyond :data:`NEIGHBOURHOOD_RANGES` lengths)
the answer is the prior; on a well measured point it is the measurement.

The steps, each a function here (NumPy, SciPy and scikit-learn; no I/O):

1. :func:`measurements`: each valid estimate is a measurement of ln RCI with the
   ln-space standard deviation of its own interval, ``ln(hi / lo) / (2 * 1.96)``; a
   row flagged ``model_mismatch`` has :data:`MISMATCH_NOISE_FACTOR` times the
   smaller of its own and the drive's unflagged rows' median (their data contradict
   the estimator's model: doubling the SD gives them a quarter of the weight of a
   clean row). Not their own interval alone: the estimator widens a flagged row's
   interval by the gap between its slip bands, which on a soil that changes under
   the wheel is the change of the soil between the bands' samples, not the error of
   the estimate (on the learned-soil demo's drives the flagged rows' intervals say an
   ln-SD of 2.7-4.3 for a real error of 0.04-0.10, the unflagged rows' 0.08-0.11 for
   0.02-0.03). Of that SD, ``shared_sd`` (the estimator's ``model_discrepancy``,
   :data:`MODEL_DISCREPANCY_LN` by default) is an error shared by every row of the
   drive (a tire width or load it is wrongly told biases all of them alike): the
   kriging takes it as one error of the drive (:mod:`~terratrac.mobility.shared_error`),
   the rest as the row's own. An estimate is the estimator's slow filter's weighted
   mean of the samples before it (weights ``lambda^k``), so it can be placed where the
   wheel was ``lag_rows`` rows earlier: the filter's mean age ``lambda / (1 - lambda)``
   (99 rows at the estimator's default 0.99; ``terratrac.soil_map.estimate_lag_rows``).
   Invalid rows, and rows without a finite position or interval, are left out.
2. :func:`thin`: consecutive measurements are averaged over steps of the distance
   driven (``floor(s / step)``, s the path length), so that a 100 Hz log does not
   make an n^3 problem. The noise is not divided by sqrt(k): the estimator's
   consecutive estimates share most of their data (its filter remembers many
   samples), so a step's ln-SD is the root mean square of its members' (what k
   copies of one measurement would have), which is conservative.
3. :func:`fit_range_m`: the correlation length maximising the marginal likelihood
   (scikit-learn's :class:`~sklearn.gaussian_process.GaussianProcessRegressor`,
   variance fixed at the prior's), between the thinning step and the extent of the
   points; when there are too few points or the optimum is at a bound, the data
   do not identify it and :data:`DEFAULT_RANGE_M` is used. A fitted length is
   uncertain (one path identifies it poorly): :func:`length_mixture` takes its
   standard deviation in ln l from the likelihood's curvature and mixes three
   lengths about the optimum, weighted by their likelihoods (a Bayesian model
   average). A given length is used alone.
4. :class:`SoilField`: the kriged ln RCI and its standard deviation at any points,
   from the measurements within :data:`NEIGHBOURHOOD_RANGES` lengths of them (with
   several lengths, the predictive mixture: the weighted mean, and the weighted
   variances plus the spread of the means);
   :func:`~terratrac.mobility.cells.log_normal_moments` turns them into the
   log-normal's mean and SD [kPa] that ``terratrac map --rci-raster
   --rci-sd-raster`` reads back into the same ln-space mean and SD
   (:func:`~terratrac.mobility.cells.log_normal_parameters`).

:func:`learn_soil` runs steps 2 to 4 on the measurements of one or more drives: what
``terratrac soil-map`` does offline and the live node's soil map does each time new
thinned points arrived, so that both give the same field on the same rows.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from terratrac.mobility.cells import log_normal_moments, log_normal_parameters

__all__ = [
    "DEFAULT_RANGE_M",
    "DEFAULT_STEP_M",
    "MAX_FIT_POINTS",
    "MIN_MIXED_SD_LN",
    "MISMATCH_NOISE_FACTOR",
    "MODEL_DISCREPANCY_LN",
    "NEIGHBOURHOOD_RANGES",
    "LearnedSoil",
    "Measurements",
    "RangeFit",
    "SoilField",
    "SoilPrior",
    "covariance",
    "fit_range_m",
    "learn_soil",
    "length_mixture",
    "length_weights",
    "log_marginal_likelihood",
    "measurements",
    "thin",
]

F64 = NDArray[np.float64]

Z95 = 1.959963984540054
"""The standard normal's 97.5 % quantile: a 95 % interval is the mean +- Z95 SD."""

MISMATCH_NOISE_FACTOR = 2.0
"""Factor on the ln-SD of a row flagged ``model_mismatch`` (a quarter of the weight)."""

MODEL_DISCREPANCY_LN = 0.05
"""The estimator's default ``model_discrepancy`` [-] (``EstimatorConfig``): the ln-SD of
its intervals that no number of samples removes, an error shared by all of a drive's rows."""

NOISE_FLOOR_LN = 0.01
"""Smallest ln-SD of a measurement [-] (1 %): a zero-width interval is not certainty, and
two measurements at one place would make the kriging system singular."""

DEFAULT_RANGE_M = 20.0
"""Correlation length when the data do not identify it [m]: cone-index surveys of fields
and tracks find correlation over some tens of metres."""

DEFAULT_STEP_M = 1.0
"""Thinning step along the path [m] (widened to keep at most :data:`MAX_FIT_POINTS`)."""

MAX_FIT_POINTS = 2000
"""Most thinned points of one soil map (their kriging system is this square)."""

MIN_FIT_POINTS = 10
"""Fewest thinned points for fitting the correlation length."""

NEIGHBOURHOOD_RANGES = 8.0
"""Measurements farther than this many correlation lengths from the cells are left out of
their kriging: the Matérn 3/2 correlation there is (1 + 8 sqrt(3)) exp(-8 sqrt(3)) = 1.4e-5."""

_PREDICT_BATCH = 2048
"""Cells per kriging call (bounds the cells x points covariance matrix in memory)."""

CURVATURE_STEP_LN = 0.1
"""Step in ln l of the second difference of the log marginal likelihood (:func:`length_mixture`)."""

MIN_MIXED_SD_LN = 0.075
"""A fitted length whose SD in ln l is under this is used alone (:func:`length_mixture`).
Mixing it would change the kriged SD little (on three of the soil-field tests' Matérn
fields an SD of 0.075 moved it by 2.8 % at most, 0.8 % at the 95th percentile; 0.05 by
1.4 % and 0.3 %) for three krigings' cost: long drives know the length this well (the
soil-map benchmark's 3.6 km drives: 0.026 and 0.050), and mixing the costlier of them took
its soil map from ~50 s to 92 s."""

MIXTURE_NODES = 3
"""Lengths a fitted field mixes (:func:`length_mixture`): each is kriged, so the cost is this times
one length's."""

_BOUND_TOLERANCE = 0.02
"""A fitted length within 2 % (in ln) of a bound of the search is at the bound."""


@dataclass(frozen=True, slots=True)
class SoilPrior:
    """The soil expected where nothing was measured: a log-normal RCI.

    Attributes
    ----------
    rci_kpa, rci_sd_kpa
        Mean (> 0) and standard deviation (> 0) of the RCI [kPa].
    """

    rci_kpa: float
    rci_sd_kpa: float

    def __post_init__(self) -> None:
        if not (self.rci_kpa > 0 and math.isfinite(self.rci_kpa)):
            raise ValueError(f"prior rci_kpa must be > 0, got {self.rci_kpa!r}")
        if not (self.rci_sd_kpa > 0 and math.isfinite(self.rci_sd_kpa)):
            raise ValueError(f"prior rci_sd_kpa must be > 0, got {self.rci_sd_kpa!r}")

    @property
    def ln_mean(self) -> float:
        """ln-space mean mu0 = ln m - s0^2 / 2 [ln kPa]."""
        return float(log_normal_parameters(self.rci_kpa, self.rci_sd_kpa)[0])

    @property
    def ln_sd(self) -> float:
        """ln-space standard deviation s0 = sqrt(ln(1 + sd^2 / m^2)) [-]."""
        return float(log_normal_parameters(self.rci_kpa, self.rci_sd_kpa)[1])


@dataclass(frozen=True)
class Measurements:
    """Measurements of ln RCI at positions in metres, in the order they were driven.

    Attributes
    ----------
    x_m, y_m
        Positions [m] in a metric frame.
    ln_rci
        ln RCI [ln kPa].
    ln_sd
        Standard deviation of each ln RCI's own error [-] (independent of the others').
    shared_sd
        Standard deviation of the error each shares with its drive [-] (one draw for
        the drive); empty: zeros.
    drive
        The drive of each (an integer as a float); empty: zeros (one drive).
    """

    x_m: F64
    y_m: F64
    ln_rci: F64
    ln_sd: F64
    shared_sd: F64 = field(default_factory=lambda: np.empty(0))
    drive: F64 = field(default_factory=lambda: np.empty(0))

    def __post_init__(self) -> None:
        for name in ("shared_sd", "drive"):
            if getattr(self, name).size == 0:
                object.__setattr__(self, name, np.zeros(self.x_m.size))

    def __len__(self) -> int:
        return int(self.x_m.size)

    @property
    def positions(self) -> F64:
        """The positions as an ``(n, 2)`` array [m]."""
        return np.column_stack([self.x_m, self.y_m])

    @property
    def shares_error(self) -> bool:
        """Whether some measurement has an error shared with its drive (``shared_sd > 0``)."""
        return bool(np.any(self.shared_sd > 0))

    def where(self, keep: NDArray[np.bool_]) -> Measurements:
        """Return the measurements where ``keep`` is true (in their order)."""
        return Measurements(*(getattr(self, name)[keep] for name in _FIELDS))

    @staticmethod
    def concatenate(parts: Sequence[Measurements]) -> Measurements:
        """Join several drives' measurements (in the order given)."""
        return Measurements(
            *(np.concatenate([getattr(p, name) for p in parts]) for name in _FIELDS)
        )


_FIELDS = ("x_m", "y_m", "ln_rci", "ln_sd", "shared_sd", "drive")


def measurements(
    x_m: ArrayLike,
    y_m: ArrayLike,
    rci_kpa: ArrayLike,
    rci_lo_kpa: ArrayLike,
    rci_hi_kpa: ArrayLike,
    valid: ArrayLike,
    mismatch: ArrayLike,
    *,
    shared_sd: float = 0.0,
    lag_rows: float = 0.0,
) -> Measurements:
    """Return the measurements of ln RCI in one drive's rows (module docstring, step 1).

    Parameters
    ----------
    x_m, y_m
        Positions [m].
    rci_kpa, rci_lo_kpa, rci_hi_kpa
        The estimate and its 95 % interval [kPa].
    valid
        Rows with an estimate.
    mismatch
        Rows flagged ``model_mismatch``: their ln-SD is :data:`MISMATCH_NOISE_FACTOR`
        times the smaller of their own and the median of the drive's unflagged rows'
        (their own when no row is unflagged).
    shared_sd
        The part of every row's ln-SD that all the drive's rows share [-], >= 0 (the
        estimator's ``model_discrepancy``); 0: each row's error is its own.
    lag_rows
        Rows by which an estimate lags the soil under the wheel, >= 0 (the estimator's
        slow filter's mean age): a row's position is the one ``lag_rows`` rows earlier,
        interpolated between the rows with a position (the first row's before it); 0:
        its own. Meant for the log's consecutive samples (``terratrac estimate`` writes
        one row a sample).

    Returns
    -------
    Measurements
        The usable rows (valid, finite and positive RCI and bounds, finite position),
        in their order: a row's total ln-SD ``s`` is ``max(ln(hi / lo) / (2 Z95),
        NOISE_FLOOR_LN)`` (for a flagged row as above), its own
        ``max(sqrt(s^2 - shared_sd^2), NOISE_FLOOR_LN)`` and its shared ``shared_sd``.

    Examples
    --------
    >>> m = measurements([0.0], [0.0], [100.0], [50.0], [200.0], [True], [False])
    >>> round(float(m.ln_sd[0]), 4)
    0.3536
    >>> m = measurements([0.0, 1.0], [0.0, 0.0], [100.0, 100.0], [50.0, 1.0], [200.0, 1e4],
    ...                  [True, True], [False, True], shared_sd=0.1)
    >>> np.round(m.ln_sd, 4).tolist(), m.shared_sd.tolist()
    ([0.3392, 0.7002], [0.1, 0.1])
    """
    if not (shared_sd >= 0 and math.isfinite(shared_sd)):
        raise ValueError(f"shared_sd must be >= 0 and finite, got {shared_sd!r}")
    if not (lag_rows >= 0 and math.isfinite(lag_rows)):
        raise ValueError(f"lag_rows must be >= 0 and finite, got {lag_rows!r}")
    x = np.asarray(x_m, dtype=float)
    y = np.asarray(y_m, dtype=float)
    if lag_rows > 0:
        x, y = _lagged(x, y, lag_rows)
    rci = np.asarray(rci_kpa, dtype=float)
    lo = np.asarray(rci_lo_kpa, dtype=float)
    hi = np.asarray(rci_hi_kpa, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        usable = (
            np.asarray(valid, dtype=bool)
            & np.isfinite(x)
            & np.isfinite(y)
            & np.isfinite(rci)
            & np.isfinite(lo)
            & np.isfinite(hi)
            & (lo > 0)
            & (rci > 0)
            & (hi >= lo)
        )
        sd = np.log(hi[usable] / lo[usable]) / (2.0 * Z95)
    sd = np.maximum(sd, NOISE_FLOOR_LN)
    flagged = np.asarray(mismatch, dtype=bool)[usable]
    if flagged.any():
        typical = float(np.median(sd[~flagged])) if not flagged.all() else math.inf
        sd = np.where(flagged, MISMATCH_NOISE_FACTOR * np.minimum(sd, typical), sd)
    if shared_sd > 0:
        own = np.sqrt(np.maximum(sd**2 - shared_sd**2, NOISE_FLOOR_LN**2))
        shared = np.full(sd.size, float(shared_sd))
        return Measurements(x[usable], y[usable], np.log(rci[usable]), own, shared)
    return Measurements(x[usable], y[usable], np.log(rci[usable]), sd)


def _lagged(x_m: F64, y_m: F64, lag_rows: float) -> tuple[F64, F64]:
    """Return the positions ``lag_rows`` rows earlier (interpolated by row; NaN stays NaN) [m]."""
    known = np.isfinite(x_m) & np.isfinite(y_m)
    if not known.any():
        return x_m, y_m
    row = np.arange(x_m.size, dtype=float)
    at = row - lag_rows
    x = np.interp(at, row[known], x_m[known])
    y = np.interp(at, row[known], y_m[known])
    return np.where(known, x, np.nan), np.where(known, y, np.nan)


def thin(points: Measurements, step_m: float) -> Measurements:
    """Average consecutive measurements over steps of the distance driven (step 2).

    Parameters
    ----------
    points
        One drive's measurements, in the order driven.
    step_m
        Length of path of one step [m], > 0.

    Returns
    -------
    Measurements
        One point per step with a measurement: the mean position and ln RCI, and the
        root mean square of the members' ln-SDs, own and shared (module docstring: not
        divided by sqrt(k)), of the members' drive.

    Examples
    --------
    >>> p = Measurements(np.array([0.0, 0.4, 1.2]), np.zeros(3), np.log([100.0, 100.0, 200.0]),
    ...                  np.array([0.1, 0.3, 0.2]))
    >>> t = thin(p, 1.0)
    >>> t.x_m.tolist(), np.round(np.exp(t.ln_rci), 6).tolist(), np.round(t.ln_sd, 6).tolist()
    ([0.2, 1.2], [100.0, 200.0], [0.223607, 0.2])
    """
    if not step_m > 0:
        raise ValueError(f"step_m must be > 0, got {step_m!r}")
    if len(points) == 0:
        return points
    hops = np.hypot(np.diff(points.x_m), np.diff(points.y_m))
    travelled = np.concatenate([[0.0], np.cumsum(hops)])
    _, group = np.unique(np.floor(travelled / step_m), return_inverse=True)
    count = np.bincount(group).astype(float)

    def mean(values: F64) -> F64:
        return np.asarray(np.bincount(group, weights=values) / count, dtype=np.float64)

    return Measurements(
        mean(points.x_m),
        mean(points.y_m),
        mean(points.ln_rci),
        np.sqrt(mean(points.ln_sd**2)),
        np.sqrt(mean(points.shared_sd**2)),
        mean(points.drive),
    )


def path_length_m(points: Measurements) -> float:
    """Length of the path through the points in their order [m]."""
    return float(np.sum(np.hypot(np.diff(points.x_m), np.diff(points.y_m))))


def covariance(distance_m: ArrayLike, range_m: float, ln_sd: float) -> F64:
    """Matérn 3/2 covariance of ln RCI at a distance [-]: the field's prior covariance.

    ``s0^2 (1 + sqrt(3) h / l) exp(-sqrt(3) h / l)`` with h the distance, l the
    correlation length and s0 the prior's ln-SD (scikit-learn's ``Matern(nu=1.5)``).

    Examples
    --------
    >>> covariance([0.0, 10.0], 10.0, 1.0).round(4).tolist()
    [1.0, 0.4834]
    """
    r = math.sqrt(3.0) * np.asarray(distance_m, dtype=float) / range_m
    return np.asarray(ln_sd**2 * (1.0 + r) * np.exp(-r), dtype=np.float64)


def _kernel(
    prior: SoilPrior, range_m: float, bounds: tuple[float, float] | str, *, shared: bool
) -> object:
    """scikit-learn's kernel of :func:`covariance` (variance fixed, length in ``bounds``).

    With ``shared``, of inputs ``(x, y, drive, shared_sd)``: the field's kernel of the
    positions plus the drives' shared errors (:mod:`~terratrac.mobility.shared_error`).
    """
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern

    field_kernel = ConstantKernel(prior.ln_sd**2, constant_value_bounds="fixed") * Matern(
        length_scale=range_m, length_scale_bounds=bounds, nu=1.5
    )
    if not shared:
        return field_kernel
    from terratrac.mobility.shared_error import OnPlane, SharedError

    return OnPlane(field_kernel) + SharedError()


def _inputs(points: Measurements) -> F64:
    """Return the regressor's inputs of the points: positions (with drive and shared SD if any)."""
    if not points.shares_error:
        return points.positions
    return np.column_stack([points.x_m, points.y_m, points.drive, points.shared_sd])


def _length_of(gp: object, shared: bool) -> float:
    """Return the correlation length of a fitted regressor's kernel [m]."""
    kernel = gp.kernel_  # type: ignore[attr-defined]
    field_kernel = kernel.k1.kernel if shared else kernel
    return float(field_kernel.k2.length_scale)


def _regressor(
    points: Measurements, prior: SoilPrior, range_m: float, bounds: tuple[float, float] | None
) -> object:
    """Return a Gaussian process fitted to ``points`` about the prior's mean (bounds: fit l)."""
    from sklearn.gaussian_process import GaussianProcessRegressor

    gp = GaussianProcessRegressor(
        kernel=_kernel(
            prior, range_m, bounds if bounds is not None else "fixed", shared=points.shares_error
        ),
        alpha=points.ln_sd**2,
        optimizer="fmin_l_bfgs_b" if bounds is not None else None,
        n_restarts_optimizer=2 if bounds is not None else 0,
        normalize_y=False,
        copy_X_train=False,
        random_state=0,
    )
    with warnings.catch_warnings():
        # a length at a bound of the search is reported by fit_range_m, not as a warning
        warnings.simplefilter("ignore")
        gp.fit(_inputs(points), points.ln_rci - prior.ln_mean)
    return gp


def _query_inputs(query: F64, shared: bool) -> F64:
    """Return the regressor's inputs of ``(n, 2)`` points to predict at (no shared error)."""
    if not shared:
        return query
    from terratrac.mobility.shared_error import query_inputs

    return query_inputs(query)


@dataclass(frozen=True, slots=True)
class RangeFit:
    """The correlation length of a soil map and where it comes from.

    Attributes
    ----------
    range_m
        The correlation length [m]: given, the default, or the likelihood's best.
    source
        ``"given"``, ``"fitted"`` (marginal likelihood) or ``"default"``.
    note
        Why the default, or the search's bounds; empty when given.
    lengths_m, weights
        The lengths mixed by the kriging [m] and their weights (summing to 1): a
        fitted length's :func:`length_mixture`; empty for a given or default length,
        which is used alone.
    """

    range_m: float
    source: str
    note: str
    lengths_m: tuple[float, ...] = ()
    weights: tuple[float, ...] = ()

    @property
    def mixture(self) -> tuple[tuple[float, float], ...]:
        """The ``(length [m], weight)`` pairs the field mixes: ``range_m`` alone by default."""
        if not self.lengths_m:
            return ((self.range_m, 1.0),)
        return tuple(zip(self.lengths_m, self.weights, strict=True))


def fit_range_m(
    points: Measurements, prior: SoilPrior, *, step_m: float = DEFAULT_STEP_M
) -> RangeFit:
    """Fit the correlation length by marginal likelihood, or say why not (step 3).

    Parameters
    ----------
    points
        The thinned measurements.
    prior
        The soil's prior (its ln-SD is the field's standard deviation).
    step_m
        The thinning step [m]: the shortest length searched.

    Returns
    -------
    RangeFit
        ``"fitted"`` with the optimum in ``[step_m, extent]`` (extent: the diagonal of
        the points' bounding box), else ``"default"`` (:data:`DEFAULT_RANGE_M`) with
        the reason: fewer than :data:`MIN_FIT_POINTS` points, an extent under two
        steps, or an optimum at a bound of the search.
    """
    if len(points) < MIN_FIT_POINTS:
        return RangeFit(
            DEFAULT_RANGE_M,
            "default",
            f"{len(points)} thinned points, fewer than {MIN_FIT_POINTS} to fit a length",
        )
    extent = float(np.hypot(np.ptp(points.x_m), np.ptp(points.y_m)))
    low, high = step_m, extent
    if high < 2.0 * low:
        return RangeFit(
            DEFAULT_RANGE_M, "default", f"the points span {extent:.3g} m, under two steps"
        )
    start = min(max(DEFAULT_RANGE_M, low), high)
    gp = _regressor(points, prior, start, (low, high))
    fitted = _length_of(gp, points.shares_error)
    span = f"searched {low:.3g} to {high:.3g} m"
    if min(math.log(fitted / low), math.log(high / fitted)) < _BOUND_TOLERANCE:
        return RangeFit(
            DEFAULT_RANGE_M,
            "default",
            f"the likelihood's best length {fitted:.3g} m is at a bound ({span}): the data "
            "do not identify it",
        )
    lengths, weights, sd_ln = length_mixture(points, prior, fitted, (low, high))
    mixed = ", ".join(
        f"{length:.3g} m ({weight:.2f})" for length, weight in zip(lengths, weights, strict=True)
    )
    how = f"mixed {mixed}" if len(lengths) > 1 else f"under {MIN_MIXED_SD_LN:g}: the best alone"
    note = f"{span}; SD of ln length {sd_ln:.3g}, {how}"
    return RangeFit(fitted, "fitted", note, lengths, weights)


def log_marginal_likelihood(points: Measurements, prior: SoilPrior, range_m: float) -> float:
    """Log marginal likelihood of the points' ln RCI under a correlation length [-].

    ``-(y^T K^-1 y + ln det K + n ln 2 pi) / 2`` with ``y`` the ln RCI less the prior's
    ln mean and ``K`` the :func:`covariance` of the points plus their noise variances
    (scikit-learn's ``log_marginal_likelihood_value_``). Points with an infinite noise
    carry no information and are left out (their term, ``-ln sigma``, is the same at
    every length, and infinite).
    """
    keep = np.isfinite(points.ln_sd)
    if not keep.all():
        points = points.where(keep)
    gp = _regressor(points, prior, range_m, None)
    return float(gp.log_marginal_likelihood_value_)  # type: ignore[attr-defined]


def length_weights(points: Measurements, prior: SoilPrior, lengths_m: Sequence[float]) -> F64:
    """Posterior weights of some correlation lengths, from their marginal likelihoods [-].

    With a uniform prior over the lengths (nodes spaced evenly in ln l, as
    :func:`length_mixture`'s), the weight of ``l_k`` is ``exp(L_k) / sum_j exp(L_j)``, ``L``
    the :func:`log_marginal_likelihood`.
    """
    return _posterior([log_marginal_likelihood(points, prior, length) for length in lengths_m])


def _posterior(lml: Sequence[float]) -> F64:
    """Weights ``exp(L_k) / sum_j exp(L_j)`` of log marginal likelihoods ``L`` [-]."""
    values = np.asarray(lml, dtype=float)
    w = np.exp(values - values.max())
    return np.asarray(w / w.sum(), dtype=np.float64)


def length_mixture(
    points: Measurements,
    prior: SoilPrior,
    fitted_m: float,
    bounds_m: tuple[float, float],
) -> tuple[tuple[float, ...], tuple[float, ...], float]:
    """Return the lengths a fitted field mixes and their weights: the length's uncertainty.

    One drive's path identifies the correlation length poorly (its points see the
    field along a line), and kriging with the likelihood's best length alone is
    over-confident away from the path when the length is too long. The length's
    uncertainty is the curvature of the log marginal likelihood ``L`` in ``ln l`` at
    the optimum: ``sd = (-d^2 L / d(ln l)^2)^(-1/2)`` (a second difference over
    :data:`CURVATURE_STEP_LN`), and the field is a Bayesian model average over
    :data:`MIXTURE_NODES` lengths: the 3-point Gauss-Hermite nodes ``ln l* +- sqrt(3)
    sd`` and ``l*`` (kept within the search's bounds), weighted by their likelihoods
    (:func:`length_weights`). A length known better than :data:`MIN_MIXED_SD_LN` is
    used alone.

    Parameters
    ----------
    points, prior
        The thinned measurements and the soil's prior.
    fitted_m
        The likelihood's best length ``l*`` [m].
    bounds_m
        The search's bounds [m].

    Returns
    -------
    tuple
        The lengths [m] (ascending; ``l*`` alone when ``sd`` is under
        :data:`MIN_MIXED_SD_LN`), their weights, and ``sd`` [-] (inf when ``L`` is not
        concave at ``l*``: the nodes are then at the bounds).
    """
    centre = math.log(fitted_m)
    lml_at_fit = log_marginal_likelihood(points, prior, fitted_m)
    h = CURVATURE_STEP_LN
    below, above = (log_marginal_likelihood(points, prior, math.exp(centre + d)) for d in (-h, h))
    curvature = (below - 2.0 * lml_at_fit + above) / h**2
    sd_ln = 1.0 / math.sqrt(-curvature) if curvature < 0 else math.inf
    if sd_ln < MIN_MIXED_SD_LN:
        return (fitted_m,), (1.0,), sd_ln
    low, high = (math.log(b) for b in bounds_m)
    offset = math.sqrt(3.0) * sd_ln
    lengths = (
        math.exp(max(low, centre - offset)),
        fitted_m,
        math.exp(min(high, centre + offset)),
    )
    weights = _posterior(
        [
            log_marginal_likelihood(points, prior, lengths[0]),
            lml_at_fit,
            log_marginal_likelihood(points, prior, lengths[2]),
        ]
    )
    return lengths, tuple(float(v) for v in weights), sd_ln


class SoilField:
    """The kriged ln RCI: simple kriging about the prior, on a Matérn 3/2 field (step 4).

    Parameters
    ----------
    points
        The thinned measurements.
    prior
        The soil's prior: the mean and SD far from the points.
    range_m
        The correlation length [m], > 0.
    mixture
        ``(length [m], weight)`` pairs to mix (:func:`length_mixture`; the weights sum
        to 1); None: ``range_m`` alone.
    """

    def __init__(
        self,
        points: Measurements,
        prior: SoilPrior,
        range_m: float,
        mixture: Sequence[tuple[float, float]] | None = None,
    ) -> None:
        pairs = tuple(mixture) if mixture else ((range_m, 1.0),)
        if not all(length > 0 for length, _ in pairs) or not range_m > 0:
            raise ValueError(f"range_m must be > 0, got {range_m!r} (mixture {mixture!r})")
        self.points = points
        self.prior = prior
        self.range_m = float(range_m)
        self.mixture = tuple((float(length), float(weight)) for length, weight in pairs)

    @property
    def reach_m(self) -> float:
        """Distance beyond which a measurement is left out of a cell's kriging [m]."""
        return NEIGHBOURHOOD_RANGES * max(length for length, _ in self.mixture)

    @property
    def shortest_m(self) -> float:
        """The shortest length mixed [m]: the scale on which the field is smooth."""
        return min(length for length, _ in self.mixture)

    def predict_ln(self, x_m: ArrayLike, y_m: ArrayLike) -> tuple[F64, F64]:
        """Kriged ln RCI and its standard deviation at points [ln kPa, -].

        For each length of the mixture, the measurements within
        :data:`NEIGHBOURHOOD_RANGES` lengths of the points' bounding box are kriged
        together, and a point farther than that from all of them has the prior's ln
        mean and SD. Several lengths make the predictive mixture: the mean
        ``sum w_k m_k`` and the variance ``sum w_k (s_k^2 + (m_k - mean)^2)`` (the
        lengths' variances and the spread of their means), summed as departures from
        the prior's (``sum w_k = 1``), so that a point no length reaches has the prior's
        ln mean and SD exactly.

        Parameters
        ----------
        x_m, y_m
            Positions [m] in the measurements' frame (any equal shapes).

        Returns
        -------
        tuple of numpy.ndarray
            The posterior ln-space mean and standard deviation, in the shape of ``x_m``.
        """
        x = np.asarray(x_m, dtype=float)
        y = np.asarray(y_m, dtype=float)
        shape = np.broadcast_shapes(x.shape, y.shape)
        query = np.column_stack(
            [np.broadcast_to(x, shape).ravel(), np.broadcast_to(y, shape).ravel()]
        )
        if len(self.mixture) == 1:
            mean, sd = self._krige(query, self.mixture[0][0])
            return mean.reshape(shape), sd.reshape(shape)
        parts = [(weight, *self._krige(query, length)) for length, weight in self.mixture]
        # about the prior: where no length reaches, every term is 0 and the mixture is the
        # prior exactly, even when the weights' float sum is not exactly 1
        mu0, s0 = self.prior.ln_mean, self.prior.ln_sd
        mean = mu0 + sum((w * (m - mu0) for w, m, _ in parts), np.zeros(query.shape[0]))
        var = s0**2 + sum(
            (w * ((s**2 - s0**2) + (m - mean) ** 2) for w, m, s in parts),
            np.zeros(query.shape[0]),
        )
        return mean.reshape(shape), np.sqrt(var).reshape(shape)

    def _krige(self, query: F64, range_m: float) -> tuple[F64, F64]:
        """Krige with one length at ``(n, 2)`` points: the ln mean and SD, flat."""
        from scipy.spatial import cKDTree

        reach = NEIGHBOURHOOD_RANGES * range_m
        mean = np.full(query.shape[0], self.prior.ln_mean)
        sd = np.full(query.shape[0], self.prior.ln_sd)
        local = self._near(query, reach)
        if len(local) and query.size:
            distance, _ = cKDTree(local.positions).query(query, distance_upper_bound=reach)
            near = np.flatnonzero(np.isfinite(distance))
            if near.size:
                gp = _regressor(local, self.prior, range_m, None)
                if local.shares_error:
                    # a cell's covariance with the measurements is the field's alone (its
                    # inputs share no error): predict with the field's kernel, the fit's
                    # factor and weights holding the drives' shared errors
                    gp.kernel_ = gp.kernel_.k1  # type: ignore[attr-defined]
                for start in range(0, near.size, _PREDICT_BATCH):
                    rows = near[start : start + _PREDICT_BATCH]
                    at = _query_inputs(query[rows], local.shares_error)
                    m, s = gp.predict(at, return_std=True)  # type: ignore[attr-defined]
                    mean[rows] = self.prior.ln_mean + m
                    sd[rows] = s
        return mean, sd

    def predict_kpa(self, x_m: ArrayLike, y_m: ArrayLike) -> tuple[F64, F64]:
        """Return the log-normal RCI's mean and standard deviation at points [kPa].

        ``mean = exp(mu + s^2 / 2)`` and ``sd = mean sqrt(exp(s^2) - 1)`` of the kriged
        ln-space ``mu`` and ``s`` (:meth:`predict_ln`), which
        :func:`~terratrac.mobility.cells.log_normal_parameters` turns back into them.
        """
        return log_normal_moments(*self.predict_ln(x_m, y_m))

    def _near(self, query: F64, reach_m: float) -> Measurements:
        """Return the measurements within ``reach_m`` of the query's bounding box."""
        p = self.points
        if not query.size or not len(p):
            return p
        (x0, y0), (x1, y1) = query.min(axis=0), query.max(axis=0)
        dx = np.maximum(np.maximum(x0 - p.x_m, p.x_m - x1), 0.0)
        dy = np.maximum(np.maximum(y0 - p.y_m, p.y_m - y1), 0.0)
        keep = np.hypot(dx, dy) <= reach_m
        return p.where(keep)


@dataclass(frozen=True)
class LearnedSoil:
    """The field learned from some drives, and how (:func:`learn_soil`).

    Attributes
    ----------
    field
        The kriged ln RCI.
    fit
        Its correlation length and where it comes from.
    step_m
        The thinning step used [m].
    points
        The thinned measurements.
    """

    field: SoilField
    fit: RangeFit
    step_m: float
    points: Measurements


def learn_soil(
    drives: Sequence[Measurements],
    prior: SoilPrior,
    *,
    step_m: float = DEFAULT_STEP_M,
    range_m: float | RangeFit | None = None,
) -> LearnedSoil:
    """Thin each drive, fit (or take) the correlation length and krige (steps 2 to 4).

    Parameters
    ----------
    drives
        Each drive's measurements in the order driven (:func:`measurements`); at
        least one measurement in all. The k-th drive's points get ``drive`` k: the
        errors they share are the drive's own, independent of the other drives'.
    prior
        The soil far from the drives.
    step_m
        Thinning step [m], widened to ``total path / MAX_FIT_POINTS`` so that at most
        :data:`MAX_FIT_POINTS` points are kriged.
    range_m
        The correlation length [m], used alone (given: no uncertainty); a
        :class:`RangeFit` to use again as it is (its lengths and weights); None fits it
        (:func:`fit_range_m`, mixing lengths about the best).

    Returns
    -------
    LearnedSoil
        The field, the length's origin, the step and the thinned points.
    """
    total = sum(path_length_m(d) for d in drives)
    step = max(step_m, total / MAX_FIT_POINTS)
    points = Measurements.concatenate(
        [
            replace(thinned, drive=np.full(len(thinned), float(k)))
            for k, thinned in enumerate(thin(m, step) for m in drives)
            if len(thinned)
        ]
    )
    if isinstance(range_m, RangeFit):
        fit = range_m
    elif range_m is not None:
        fit = RangeFit(range_m, "given", "")
    else:
        fit = fit_range_m(points, prior, step_m=step)
    return LearnedSoil(SoilField(points, prior, fit.range_m, fit.mixture), fit, step, points)
