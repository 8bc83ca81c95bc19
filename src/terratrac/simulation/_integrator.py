"""The simulator's right-hand side and its ROS2 step, as plain functions numba compiles.

:mod:`terratrac.simulation.dynamics` documents the equations and the method;
this module holds their one implementation, over flat arrays (numba cannot
call methods of the robot and terrain objects): :func:`evaluate_into` is the
right-hand side with its Jacobian entries and algebraic quantities,
:func:`advance` integrates one sample period with error-controlled ROS2 steps
(and steps exactly onto every RCI boundary). They call the models' scalar
bodies (:mod:`terratrac.models.slip`, :mod:`terratrac.models.brixius`'s
:func:`~terratrac.models.scalar.traction_terms_of` or a tabulated ground law's
:func:`~terratrac.models.traction_table.table_terms_of`,
:mod:`terratrac.models.motor`, :mod:`terratrac.models.load_transfer`,
:func:`terratrac.terrain.height_on`), registered with numba as jitable.

:func:`kernels` compiles both on first use, cached on disk
(:func:`terratrac.jit.compiled`); with
``NUMBA_DISABLE_JIT=1`` they run as plain Python (same results, much slower).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import cast

import numpy as np

from terratrac.jit import compiled, kernel
from terratrac.models.arrays import FloatArray
from terratrac.models.brixius import travel_direction_scalar
from terratrac.models.load_transfer import static_wheel_loads, transferred_wheel_loads_scalar
from terratrac.models.motor import limited_torque_scalar
from terratrac.models.scalar import traction_terms_of
from terratrac.models.slip import relaxed_slip_scalar
from terratrac.models.traction_table import TABLE_HELPERS, table_terms_of
from terratrac.terrain import height_on

# Parameter vector P
P_M, P_G, P_R, P_INV_J, P_N, P_LF, P_LR, P_INV_L, P_A_LOAD, P_K_DRAG, P_W_MIN = range(11)
P_V0, P_SIGMA, P_TAU_C, P_PAPER, P_C1, P_C2, P_C3, P_C4, P_C5, P_C6 = range(11, 21)
P_T_PEAK, P_POWER, P_W_TOP, P_K_BN, P_SIZE = 21, 22, 23, 24, 25

# Step-control vector C
C_TOL_SPEED, C_TOL_WHEEL, C_TOL_SLIP, C_TOL_REL, C_SAFETY, C_GROW, C_SHRINK = range(7)
C_H_MIN, C_RESTART, C_EDGE, C_ACCEPT_N, C_SIZE = 7, 8, 9, 10, 11

# Layout of the evaluation vector (torque-free: the wheel rows get the drive
# torque added by the caller):
# 0-5   dy/dt without the drive torque, y = (x, V, omega_f, omega_r, s_f, s_r)
# 6-13  front Jacobian entries: j_ww, j_ws, j_wv, j_sw, j_ss, j_sv, j_vw, j_vs
# 14-21 rear Jacobian entries, same order
# 22    j_vv (dVdot/dV)
# then (front, rear) pairs: body force F_b = NT W, rim force F_w, load, slip
# kappa, Bn, RCI; then the pitch [rad] and the drag [N].
O_JF, O_JR, O_JVV = 6, 14, 22
O_FB, O_FW, O_LOAD, O_SLIP, O_BN, O_RCI = 23, 25, 27, 29, 31, 33
O_PITCH, O_DRAG, O_SIZE = 35, 36, 37

NEWTON_ITERATIONS = 50
"""Most Newton iterations of the load-transfer solve (it takes one or two)."""

NEWTON_ACCEPT_N = 1e-2
"""Newton step on F_x [N] below which the load-transfer solve stops.

The residual |R''/R'| of F_x - n (F_bf(W_f(F_x)) + F_br(W_r(F_x))) is below 1e-5 per N
for the Brixius force law, so the error left after such a step is below 1e-9 N."""


def _evaluate_signature(nb: ModuleType) -> object:
    """:func:`evaluate_into`'s one numba signature."""
    f8, vec = nb.float64, nb.Array(nb.float64, 1, "C")
    return f8(f8, f8, f8, f8, f8, f8, f8, vec, vec, vec, vec, vec, vec, vec, vec)


def _advance_signature(nb: ModuleType) -> object:
    """:func:`advance`'s one numba signature."""
    f8, vec = nb.float64, nb.Array(nb.float64, 1, "C")
    return nb.Tuple((f8, f8, nb.int64))(
        vec, vec, f8, f8, f8, f8, f8, f8, vec, vec, vec, vec, vec, vec, vec, vec, vec, vec
    )


@kernel(_evaluate_signature, lambda: _HELPERS)
def evaluate_into(
    v: float,
    wf: float,
    wr: float,
    sf: float,
    sr: float,
    xt: float,
    fx: float,
    p: FloatArray,
    bounds: FloatArray,
    rci_k: FloatArray,
    start_m: FloatArray,
    height_m: FloatArray,
    sine: FloatArray,
    table: FloatArray,
    out: FloatArray,
) -> float:
    """Write the right-hand side at a state into ``out``; return the solved F_x [N].

    ``xt`` is the position for the terrain lookup (x, or x held on one side of
    an RCI boundary while a step ends exactly on it); ``fx`` the warm start of
    the load-transfer solve (eq. 12-13 with eq. 10: Newton on F_x). ``table``
    is empty for eq. 3-5, or a tabulated ground law
    (:attr:`terratrac.models.traction_table.TractionTable.flat`, evaluated by
    :func:`~terratrac.models.traction_table.table_terms_of`) that replaces them.
    """
    m, g, r, inv_j, n = p[P_M], p[P_G], p[P_R], p[P_INV_J], p[P_N]
    lf, lr = p[P_LF], p[P_LR]
    a_load, k_drag, w_min = p[P_A_LOAD], p[P_K_DRAG], p[P_W_MIN]
    sigma, tau_c, v0 = p[P_SIGMA], p[P_TAU_C], p[P_V0]
    c1, c2, c3, c4, c5, c6 = p[P_C1], p[P_C2], p[P_C3], p[P_C4], p[P_C5], p[P_C6]
    # pitch from the heights under the two axles
    sb = height_on(xt + lf, start_m, height_m, sine) - height_on(xt - lr, start_m, height_m, sine)
    sb *= p[P_INV_L]
    sb = 1.0 if sb > 1.0 else (-1.0 if sb < -1.0 else sb)
    cb = math.sqrt(1.0 - sb * sb)
    kf = rci_k[int(np.searchsorted(bounds, xt + lf, side="right"))]
    kr = rci_k[int(np.searchsorted(bounds, xt - lr, side="right"))]
    # contact slip kappa (relaxed eq. 1) with its partials, and ds/dt
    kaf, kwf, kvf, ksf, sdf, dwf, dvf, dsf, uf = relaxed_slip_scalar(v, wf, sf, r, sigma, tau_c)
    kar, kwr, kvr, ksr, sdr, dwr, dvr, dsr, ur = relaxed_slip_scalar(v, wr, sr, r, sigma, tau_c)
    # signed weight of the motion resistance: against the hub's travel (physical),
    # or sgn(kappa) faded in from rest (eq. 5 as printed)
    paper = p[P_PAPER] != 0.0
    tabulated = table.size > 0
    if paper:
        tvf = travel_direction_scalar(uf, v0)[0] * (1.0 if kaf >= 0.0 else -1.0)
        tvr = travel_direction_scalar(ur, v0)[0] * (1.0 if kar >= 0.0 else -1.0)
    else:
        tvf = travel_direction_scalar(v, v0)[0]
        tvr = tvf
    w0f, w0r = static_wheel_loads(m * g * cb, lf, lr, n)
    w_f = w0f
    w_r = w0r
    bnf = bnr = 1.0
    gtf = ntf = dgsf = dgbf = dnsf = dnbf = 0.0
    gtr = ntr = dgsr = dgbr = dnsr = dnbr = 0.0
    bf = br = 0.0
    for _ in range(NEWTON_ITERATIONS):
        w_f, w_r = transferred_wheel_loads_scalar(w0f, w0r, a_load, fx, w_min)
        bnf = kf / w_f
        bnr = kr / w_r
        if tabulated:
            gtf, ntf, dgsf, dgbf, dnsf, dnbf = table_terms_of(kaf, w_f, bnf, tvf, table)
            gtr, ntr, dgsr, dgbr, dnsr, dnbr = table_terms_of(kar, w_r, bnr, tvr, table)
        else:
            gtf, ntf, dgsf, dgbf, dnsf, dnbf = traction_terms_of(
                kaf, bnf, tvf, c1, c2, c3, c4, c5, c6
            )
            gtr, ntr, dgsr, dgbr, dnsr, dnbr = traction_terms_of(
                kar, bnr, tvr, c1, c2, c3, c4, c5, c6
            )
        bf = w_f * ntf
        br = w_r * ntr
        # d(W NT)/dW = NT - Bn dNT/dBn
        gpf = ntf - bnf * dnbf
        gpr = ntr - bnr * dnbr
        step = (fx - n * (bf + br)) / (1.0 + n * a_load * (gpf - gpr))
        fx -= step
        if -NEWTON_ACCEPT_N < step < NEWTON_ACCEPT_N:
            # Newton converges quadratically: after this step the residual is
            # ~ |R''/R'| step^2 / 2 < 1e-5 step^2 < 1e-9 N. Move the loads and
            # forces to the new F_x to first order (error of the same size).
            dw = a_load * step
            bf += gpf * dw
            br -= gpr * dw
            gtf -= dgbf * bnf * dw / w_f  # dBn = -Bn dW / W
            gtr += dgbr * bnr * dw / w_r
            w_f += dw
            w_r -= dw
            bnf = kf / w_f
            bnr = kr / w_r
            break
    if paper:  # eq. 16 as printed: the net traction at the rim
        rf, rr, drf, drr = bf, br, dnsf, dnsr
    else:  # Brixius: T = r GT W
        rf, rr, drf, drr = w_f * gtf, w_r * gtr, dgsf, dgsr
    drag = -k_drag * v * abs(v)
    cwf = w_f * drf * inv_j * r  # d(r F_w / J)/dkappa
    cwr = w_r * drr * inv_j * r
    cbf = n * w_f * dnsf / m  # d(dV/dt)/dkappa
    cbr = n * w_r * dnsr / m
    out[0] = v
    out[1] = (n * (bf + br) + drag - m * g * sb) / m
    out[2] = -r * rf * inv_j
    out[3] = -r * rr * inv_j
    out[4] = sdf
    out[5] = sdr
    out[6] = -cwf * kwf
    out[7] = -cwf * ksf
    out[8] = -cwf * kvf
    out[9] = dwf
    out[10] = dsf
    out[11] = dvf
    out[12] = cbf * kwf
    out[13] = cbf * ksf
    out[14] = -cwr * kwr
    out[15] = -cwr * ksr
    out[16] = -cwr * kvr
    out[17] = dwr
    out[18] = dsr
    out[19] = dvr
    out[20] = cbr * kwr
    out[21] = cbr * ksr
    out[22] = cbf * kvf + cbr * kvr - 2.0 * k_drag * abs(v) / m
    out[23] = bf
    out[24] = br
    out[25] = rf
    out[26] = rr
    out[27] = w_f
    out[28] = w_r
    out[29] = kaf
    out[30] = kar
    out[31] = bnf
    out[32] = bnr
    out[33] = kf / p[P_K_BN]
    out[34] = kr / p[P_K_BN]
    out[35] = math.asin(sb)
    out[36] = drag
    return fx


def powers_of(
    p: FloatArray, o: FloatArray, v: float, wf: float, wr: float, tf: float, tr: float
) -> tuple[float, float, float, float]:
    """Motor, slip, motion-resistance and drag power [W] at an evaluation ``o``.

    ``n sum T omega``, ``n sum F_w (r omega - V)``, ``n sum (F_w - F_b) V``, ``-F_d V``.
    """
    n, r = p[P_N], p[P_R]
    return (
        n * (tf * wf + tr * wr),
        n * (o[O_FW] * (r * wf - v) + o[O_FW + 1] * (r * wr - v)),
        n * ((o[O_FW] - o[O_FB]) + (o[O_FW + 1] - o[O_FB + 1])) * v,
        -o[O_DRAG] * v,
    )


def drive_of(p: FloatArray, command_nm: float, wheel_speed_radps: float) -> tuple[float, float]:
    """Return the drive's torque for a command at a wheel speed, and its slope (models.motor)."""
    return limited_torque_scalar(command_nm, wheel_speed_radps, p[P_T_PEAK], p[P_POWER], p[P_W_TOP])


def axle_factor(
    o: FloatArray, base: int, drive_slope: float, gam: float
) -> tuple[float, float, float, float, float, float, float, float]:
    """Invert one axle's (omega, s) block of ``I - gamma h J`` in closed form.

    ``base`` is the axle's offset in the evaluation (:data:`O_JF`, :data:`O_JR`),
    ``drive_slope`` the drive's dT/domega over J, added to the wheel's diagonal.
    Returns ``B^-1`` (row by row), ``p = gamma h B^-1 J_axle,V`` (the axle's
    response to kV: ``k_axle = B^-1 f_axle + p kV``) and ``gamma h J_V,axle``
    (the axle's entries in the V row), from which the caller forms the Schur
    complement of V.
    """
    b00 = 1.0 - gam * (o[base] + drive_slope)
    b01 = -gam * o[base + 1]
    b10 = -gam * o[base + 3]
    b11 = 1.0 - gam * o[base + 4]
    det = 1.0 / (b00 * b11 - b01 * b10)
    i00, i01, i10, i11 = b11 * det, -b01 * det, -b10 * det, b00 * det
    pw = gam * (i00 * o[base + 2] + i01 * o[base + 5])
    ps = gam * (i10 * o[base + 2] + i11 * o[base + 5])
    return i00, i01, i10, i11, pw, ps, gam * o[base + 6], gam * o[base + 7]


def ros2_step(
    y: FloatArray,
    cf: float,
    cr: float,
    h: float,
    x_lo: float,
    x_hi: float,
    o: FloatArray,
    o2: FloatArray,
    fx: float,
    p: FloatArray,
    c: FloatArray,
    bounds: FloatArray,
    rci_k: FloatArray,
    start_m: FloatArray,
    height_m: FloatArray,
    sine: FloatArray,
    table: FloatArray,
    y_new: FloatArray,
    energy: FloatArray,
) -> tuple[float, float]:
    """One ROS2 step of length h from ``y`` (whose evaluation is ``o``) into ``y_new``.

    Adds the energy increments to ``energy``; the terrain is looked up at
    positions clipped to [x_lo, x_hi]. Returns ``(error estimate, F_x)``; the
    error is the local error ``h/2 (k1 + k2)`` (ROS2 against its embedded
    first-order solution ``y + h k1``) over the tolerances, <= 1 within them.
    """
    inv_j = p[P_INV_J]
    x, v, wf, wr, sf, sr = y[0], y[1], y[2], y[3], y[4], y[5]
    gam = (1.0 + 1.0 / math.sqrt(2.0)) * h
    tf, dtf = drive_of(p, cf, wf)
    tr, dtr = drive_of(p, cr, wr)
    # Factor I - gamma h J for the arrow-shaped Jacobian: per axle the (omega, s)
    # block B = I - gamma h J_axle in closed form, p = gamma h B^-1 J_axle,V (the
    # axle's response to kV: k_axle = B^-1 f_axle + p kV), then the Schur
    # complement of V.
    f00, f01, f10, f11, pwf, psf, cvwf, cvsf = axle_factor(o, O_JF, dtf * inv_j, gam)
    r00, r01, r10, r11, pwr, psr, cvwr, cvsr = axle_factor(o, O_JR, dtr * inv_j, gam)
    schur = 1.0 - gam * o[O_JVV] - (cvwf * pwf + cvsf * psf) - (cvwr * pwr + cvsr * psr)
    inv_schur = 1.0 / schur
    # Stage 1: (I - gamma h J) k1 = f(y_n)
    fwf = o[2] + tf * inv_j
    fwr = o[3] + tr * inv_j
    gwf = f00 * fwf + f01 * o[4]
    gsf = f10 * fwf + f11 * o[4]
    gwr = r00 * fwr + r01 * o[5]
    gsr = r10 * fwr + r11 * o[5]
    k1v = (o[1] + cvwf * gwf + cvsf * gsf + cvwr * gwr + cvsr * gsr) * inv_schur
    k1wf, k1sf = gwf + pwf * k1v, gsf + psf * k1v
    k1wr, k1sr = gwr + pwr * k1v, gsr + psr * k1v
    k1x = o[0] + gam * k1v
    pm1, ps1, pr1, pd1 = powers_of(p, o, v, wf, wr, tf, tr)
    # Stage 2: (I - gamma h J) k2 = f(y_n + h k1) - 2 k1
    x2 = x + h * k1x
    xt = x_lo if x2 < x_lo else (x_hi if x2 > x_hi else x2)
    v2, wf2, wr2 = v + h * k1v, wf + h * k1wf, wr + h * k1wr
    fx = evaluate_into(
        v2,
        wf2,
        wr2,
        sf + h * k1sf,
        sr + h * k1sr,
        xt,
        fx,
        p,
        bounds,
        rci_k,
        start_m,
        height_m,
        sine,
        table,
        o2,
    )
    tf2 = drive_of(p, cf, wf2)[0]
    tr2 = drive_of(p, cr, wr2)[0]
    fwf = o2[2] + tf2 * inv_j - 2.0 * k1wf
    fwr = o2[3] + tr2 * inv_j - 2.0 * k1wr
    fsf = o2[4] - 2.0 * k1sf
    fsr = o2[5] - 2.0 * k1sr
    gwf = f00 * fwf + f01 * fsf
    gsf = f10 * fwf + f11 * fsf
    gwr = r00 * fwr + r01 * fsr
    gsr = r10 * fwr + r11 * fsr
    k2v = (o2[1] - 2.0 * k1v + cvwf * gwf + cvsf * gsf + cvwr * gwr + cvsr * gsr) * inv_schur
    k2wf, k2sf = gwf + pwf * k2v, gsf + psf * k2v
    k2wr, k2sr = gwr + pwr * k2v, gsr + psr * k2v
    k2x = o2[0] - 2.0 * k1x + gam * k2v
    pm2, ps2, pr2, pd2 = powers_of(p, o2, v2, wf2, wr2, tf2, tr2)
    # y_{n+1} = y_n + 3/2 h k1 + 1/2 h k2; the energies (J_q = 0 rows) are then the
    # trapezoid over the two stage points: the same second-order W-method
    y_new[0] = x + h * (1.5 * k1x + 0.5 * k2x)
    y_new[1] = v + h * (1.5 * k1v + 0.5 * k2v)
    y_new[2] = wf + h * (1.5 * k1wf + 0.5 * k2wf)
    y_new[3] = wr + h * (1.5 * k1wr + 0.5 * k2wr)
    y_new[4] = sf + h * (1.5 * k1sf + 0.5 * k2sf)
    y_new[5] = sr + h * (1.5 * k1sr + 0.5 * k2sr)
    half = 0.5 * h
    energy[0] = half * (pm1 + pm2)
    energy[1] = half * (ps1 + ps2)
    energy[2] = half * (pr1 + pr2)
    energy[3] = half * (pd1 + pd2)
    rel = c[C_TOL_REL]
    err = max(
        abs(half * (k1v + k2v)) / (c[C_TOL_SPEED] + rel * abs(v)),
        abs(half * (k1wf + k2wf)) / (c[C_TOL_WHEEL] + rel * abs(wf)),
        abs(half * (k1wr + k2wr)) / (c[C_TOL_WHEEL] + rel * abs(wr)),
        abs(half * (k1sf + k2sf)) / c[C_TOL_SLIP],
        abs(half * (k1sr + k2sr)) / c[C_TOL_SLIP],
    )
    return err, fx


@kernel(_advance_signature, lambda: (*_HELPERS, evaluate_into, ros2_step))
def advance(
    y: FloatArray,
    energy: FloatArray,
    cf: float,
    cr: float,
    dt: float,
    h_max: float,
    h_try: float,
    fx: float,
    o: FloatArray,
    p: FloatArray,
    c: FloatArray,
    bounds: FloatArray,
    rci_k: FloatArray,
    start_m: FloatArray,
    height_m: FloatArray,
    sine: FloatArray,
    table: FloatArray,
    crossings: FloatArray,
) -> tuple[float, float, int]:
    """Integrate one sample period ``dt`` in place (``y``, ``energy``; ``o``: evaluation at ``y``).

    Error-controlled steps up to ``h_max``: a step whose error estimate
    exceeds 1 is retried shorter (from the same state, whose evaluation stays
    valid); the next step is ``h SAFETY / sqrt(err)``, bounded by the growth
    and shrink factors. A step that would cross an RCI boundary under an axle
    is shortened to end exactly on it (two secant iterations on the step
    length, seeing only the old terrain), and the next step restarts small.
    Returns ``(next step, F_x warm start, steps taken)``.
    """
    y_new = np.empty(6)
    de = np.empty(4)
    o2 = np.empty(O_SIZE)
    remaining = dt
    split_at = math.nan
    steps = 0
    while remaining > 1e-12:
        hs = min(h_try, remaining)
        if hs > remaining - 1e-12:
            hs = remaining
        err, fx_new = ros2_step(
            y,
            cf,
            cr,
            hs,
            -math.inf,
            math.inf,
            o,
            o2,
            fx,
            p,
            c,
            bounds,
            rci_k,
            start_m,
            height_m,
            sine,
            table,
            y_new,
            de,
        )
        steps += 1
        if err > 1.0 and hs > c[C_H_MIN]:
            h_try = max(hs * max(c[C_SHRINK], c[C_SAFETY] / math.sqrt(err)), c[C_H_MIN])
            continue
        if crossings.size:
            i0 = int(np.searchsorted(crossings, y[0], side="right"))
            i1 = int(np.searchsorted(crossings, y_new[0], side="right"))
            if i0 != i1:
                b = crossings[i0] if i1 > i0 else crossings[i0 - 1]
                frac = (b - y[0]) / (y_new[0] - y[0])
                if b != split_at and 1e-6 < frac < 1.0 - 1e-6:
                    fwd = y_new[0] > y[0]
                    lo = -math.inf if fwd else b + c[C_EDGE]
                    hi = b - c[C_EDGE] if fwd else math.inf
                    for _ in range(2):
                        hs *= frac
                        err, fx_new = ros2_step(
                            y,
                            cf,
                            cr,
                            hs,
                            lo,
                            hi,
                            o,
                            o2,
                            fx,
                            p,
                            c,
                            bounds,
                            rci_k,
                            start_m,
                            height_m,
                            sine,
                            table,
                            y_new,
                            de,
                        )
                        steps += 1
                        frac = (b - y[0]) / (y_new[0] - y[0])
                    y_new[0] = b + c[C_EDGE] if fwd else b - c[C_EDGE]
                    split_at = b
                    err = math.inf
        fx = fx_new
        for i in range(6):
            y[i] = y_new[i]
        for i in range(4):
            energy[i] += de[i]
        remaining -= hs
        if err == math.inf:
            h_try = h_max * c[C_RESTART]
        elif err > 0.0:
            h_try = min(h_max, hs * min(c[C_GROW], max(c[C_SHRINK], c[C_SAFETY] / math.sqrt(err))))
        else:
            h_try = min(h_max, hs * c[C_GROW])
        h_try = max(h_try, c[C_H_MIN])
        if remaining > 1e-12:
            fx = evaluate_into(
                y[1],
                y[2],
                y[3],
                y[4],
                y[5],
                y[0],
                fx,
                p,
                bounds,
                rci_k,
                start_m,
                height_m,
                sine,
                table,
                o,
            )
    return h_try, fx, steps


EvaluateFunction = Callable[..., float]
AdvanceFunction = Callable[..., tuple[float, float, int]]

_HELPERS: tuple[Callable[..., object], ...] = (
    relaxed_slip_scalar,
    travel_direction_scalar,
    traction_terms_of,
    *TABLE_HELPERS,
    static_wheel_loads,
    transferred_wheel_loads_scalar,
    limited_torque_scalar,
    height_on,
    powers_of,
    drive_of,
    axle_factor,
)


@dataclass(slots=True)
class _Kernels:
    evaluate: EvaluateFunction
    advance: AdvanceFunction


def kernels() -> _Kernels:
    """Return :func:`evaluate_into` and :func:`advance`, compiled on the first call."""
    evaluate = compiled(evaluate_into)
    return _Kernels(cast(EvaluateFunction, evaluate), cast(AdvanceFunction, compiled(advance)))
