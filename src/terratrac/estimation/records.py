"""The one packer of the compiled steps' settings records, and the slots every route shares.

Each compiled step (:mod:`terratrac.estimation.sinkage_step`,
:mod:`terratrac.estimation.torque_step`, :mod:`terratrac.estimation.fusion_step`)
reads its settings from one flat float64 record indexed by named constants.
:func:`pack` builds such a record from ``{slot: value}`` and refuses one with a
slot left out or named twice; :func:`shared_settings` gives the slots that every
route's record starts with (:data:`~terratrac.estimation.output_stage.N_SHARED_SETTINGS`:
the output stage's and the gates both routes read), each computed once from the
robot and the settings.

:func:`gather` lays a streamed step's records one after another in one flat
buffer and returns their views in it, so that a compiled step takes the buffer
and its layout (two arguments, each unboxed once a call: numba's dispatch costs
about 80 ns an array argument) and takes its records apart again with
:func:`part1`, :func:`part2` and :func:`part3` (views, no copies).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from statistics import NormalDist

import numpy as np
from numpy.typing import NDArray

from terratrac.estimation import output_stage as o
from terratrac.estimation.settings import EstimatorConfig
from terratrac.models.arrays import FloatArray
from terratrac.models.brixius import mobility_number_coefficient
from terratrac.models.coefficients import BrixiusCoefficients
from terratrac.robot import Robot

__all__ = ["gather", "pack", "part1", "part2", "part3", "shared_settings"]


def pack(size: int, values: Mapping[int, float]) -> FloatArray:
    """Return a settings record of ``size`` float64 slots, each set from ``values``.

    Parameters
    ----------
    size
        Slots of the record.
    values
        Slot index (a step module's named constant) -> value.

    Returns
    -------
    FloatArray
        The record.

    Raises
    ------
    ValueError
        If a slot in ``range(size)`` is not given or a key lies outside it (a
        programming error: a slot added to a step but not to its packer).

    Examples
    --------
    >>> pack(2, {1: 0.5, 0: 3.0}).tolist()
    [3.0, 0.5]
    """
    if set(values) != set(range(size)):
        missing = sorted(set(range(size)) - set(values))
        extra = sorted(set(values) - set(range(size)))
        msg = f"settings record of {size} slots: slots {missing} not given, {extra} outside it"
        raise ValueError(msg)
    record = np.empty(size)
    for slot, value in values.items():
        record[slot] = value
    return record


def shared_settings(
    robot: Robot, cfg: EstimatorConfig, coefficients: BrixiusCoefficients
) -> dict[int, float]:
    """Return the slots every route's settings record starts with (``output_stage``'s).

    Parameters
    ----------
    robot
        The robot (tire factor of eq. 2, rolling radius, static load).
    cfg
        Estimator settings.
    coefficients
        The Brixius coefficients of the output stage (eq. 3-5).

    Returns
    -------
    dict
        Slot -> value, for :func:`pack`.
    """
    tire = robot.tire
    gates = cfg.filter
    return {
        o.Z_CONF: NormalDist().inv_cdf(0.5 + cfg.confidence / 2),
        o.BN_PER_RCI: float(
            mobility_number_coefficient(
                tire.width_m, tire.diameter_m, tire.section_height_m, tire.deflection_m
            )
        ),
        o.C1: coefficients.c1,
        o.C2: coefficients.c2,
        o.C3: coefficients.c3,
        o.C5: coefficients.c5,
        o.C6: coefficients.c6,
        o.PHYSICAL_BRAKING: 1.0 if cfg.traction_form == "physical" else 0.0,
        o.SCALE_FORGETTING: gates.scale_forgetting,
        o.OUTLIER2: gates.outlier_sigma**2,
        o.WARMUP: gates.warmup_samples,
        o.MIN_SNR: gates.min_snr,
        o.CHANGE_RUN: gates.change_samples,
        o.GATE_SIGMA: gates.gate_sigma,
        o.GAP_RESET_S: gates.gap_reset_s,
        o.STUCK_SAMPLES: gates.stuck_samples,
        o.SLIP_NOISE: cfg.slip_noise,
        o.SPEED_NOISE: math.hypot(
            cfg.body_speed_noise_mps, robot.radius_m * cfg.wheel_speed_noise_radps
        ),
        o.RADIUS: robot.radius_m,
        o.STANDSTILL_SPEED: gates.standstill_mps,
        o.STATIC_LOAD: robot.wheel_load_kn,
        o.LEARN_NOISE: 1.0 if cfg.learn_noise else 0.0,
        o.NOISE_FORGETTING: gates.noise_forgetting,
        o.NOISE_PRIOR: gates.noise_prior_samples,
    }


def gather(arrays: Sequence[np.ndarray]) -> tuple[np.ndarray, NDArray[np.int64], list[np.ndarray]]:
    """Lay ``arrays`` (of one dtype) one after another in one flat buffer; return their views.

    Parameters
    ----------
    arrays
        The records (1 to 3 dimensions), copied in.

    Returns
    -------
    tuple
        The buffer, its layout ``(len(arrays), 4)`` (each record's offset and
        shape, for :func:`part1`, :func:`part2`, :func:`part3`) and each record's
        view in the buffer (C-contiguous, of its shape), to keep in its place.

    Examples
    --------
    >>> flat, layout, (a, b) = gather([np.zeros(2), np.ones((2, 3))])
    >>> b[1, 2] = 5.0
    >>> flat.tolist(), layout[1].tolist()
    ([0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 5.0], [2, 2, 3, 0])
    """
    flat = np.empty(sum(a.size for a in arrays), dtype=arrays[0].dtype)
    layout = np.zeros((len(arrays), 4), dtype=np.int64)
    views = []
    offset = 0
    for i, array in enumerate(arrays):
        layout[i, 0] = offset
        layout[i, 1 : 1 + array.ndim] = array.shape
        view = flat[offset : offset + array.size].reshape(array.shape)
        view[...] = array
        views.append(view)
        offset += array.size
    return flat, layout, views


def part1(flat: np.ndarray, layout: NDArray[np.int64], i: int) -> np.ndarray:
    """Return record ``i`` (one dimension) of a buffer of :func:`gather`, a view."""
    o = layout[i, 0]
    return flat[o : o + layout[i, 1]]


def part2(flat: np.ndarray, layout: NDArray[np.int64], i: int) -> np.ndarray:
    """Return record ``i`` (two dimensions) of a buffer of :func:`gather`, a view."""
    o, a, b = layout[i, 0], layout[i, 1], layout[i, 2]
    return flat[o : o + a * b].reshape((a, b))


def part3(flat: np.ndarray, layout: NDArray[np.int64], i: int) -> np.ndarray:
    """Return record ``i`` (three dimensions) of a buffer of :func:`gather`, a view."""
    o, a, b, c = layout[i, 0], layout[i, 1], layout[i, 2], layout[i, 3]
    return flat[o : o + a * b * c].reshape((a, b, c))
