"""Tests of the longitudinal dynamics (simulation/dynamics.py and its compiled kernels)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from terratrac.errors import InputError
from terratrac.models.arrays import as_float
from terratrac.models.axle import FRONT, REAR
from terratrac.models.bekker import BekkerSoil, wheel_forces
from terratrac.models.brixius import (
    friction_coefficient,
    gross_traction_ratio,
    mobility_number,
    traction_terms_scalar,
)
from terratrac.models.motor import torque_limit_nm
from terratrac.models.traction_table import GROSS, NET, table_value_of
from terratrac.robot import GRAVITY_MPS2, load_robot
from terratrac.simulation.control import (
    OpenLoopTorque,
    PISpeedController,
    SpeedProfile,
    TorqueProfile,
)
from terratrac.simulation.dynamics import LongitudinalModel, integrate, rest_state
from terratrac.simulation.ground import BekkerGround
from terratrac.simulation.scenario import load_scenario, scenario_names, simulate
from terratrac.terrain import TerrainProfile, TerrainSegment, terrain_preset, uniform

ROBOT = load_robot("default")
N_AXLE = ROBOT.wheels // 2
R_M = ROBOT.radius_m
CO = ROBOT.tire.coefficients
HILL = TerrainProfile(
    (
        TerrainSegment(0.0, 300.0, 0.0),
        TerrainSegment(3.0, 300.0, 12.0),
        TerrainSegment(7.0, 600.0, -8.0),
        TerrainSegment(10.0, 600.0, 0.0),
    )
)
DRIVE = SpeedProfile((0.0, 2.0, 6.0, 7.0, 9.0, 10.0), (0.0, 1.2, 1.2, 1.8, 1.8, 0.8))


def run(terrain, profile=DRIVE, duration_s=12.0, controller=None, speed_mps=0.0, **kw):
    model = LongitudinalModel(ROBOT, terrain, **kw)
    return integrate(
        model,
        controller or PISpeedController(ROBOT),
        profile,
        duration_s=duration_s,
        initial_state=rest_state(speed_mps, R_M),
    )


def coast(terrain, duration_s, speed_mps=2.0, torque_nm=0.0, **kw):
    ctrl = OpenLoopTorque(TorqueProfile((0.0,), (torque_nm,)))
    return run(terrain, None, duration_s, ctrl, speed_mps, **kw)


def static_bn(rci_kpa):
    tire = ROBOT.tire
    return float(
        mobility_number(
            rci_kpa,
            tire.width_m,
            tire.diameter_m,
            ROBOT.wheel_load_kn,
            tire.section_height_m,
            tire.deflection_m,
        )
    )


@pytest.fixture(scope="module")
def hill_run():
    return run(HILL)


# -- the force law at one state ---------------------------------------------------------


@pytest.mark.parametrize(("v", "omega"), [(1.0, 3.0), (0.5, 1.6), (2.0, 7.0), (1.0, 9.0)])
def test_steady_contact_gives_eq5_on_the_body_and_eq3_at_the_rim(v, omega):
    # With the slip state at eq. 1 (ds/dt = 0) the force law sees eq. 1 exactly; the body
    # gets NT = eq. 5 (driving branch), the rim GT = eq. 3 (Brixius: T = r GT W).
    model = LongitudinalModel(ROBOT, uniform(400.0))
    s = 1.0 - v / (R_M * omega)
    ev = model.evaluate((0.0, v, omega, omega, s, s), (0.0, 0.0))
    for i in (FRONT, REAR):
        assert ev.slip[i] == pytest.approx(s, rel=1e-12)
        bn, load = ev.mobility_number[i], ev.load_n[i]
        assert ev.force_n[i] / load == pytest.approx(friction_coefficient(s, bn), rel=1e-12)
        assert ev.rim_force_n[i] / load == pytest.approx(gross_traction_ratio(s, bn), rel=1e-12)


@pytest.mark.parametrize("s", [-0.9, -0.3, -0.05, -0.005, -1e-4])
def test_a_braking_wheel_always_brakes(s):
    # Physical form: for S < 0 moving forwards NT = -A(1-e^{-C3|S|}) - (C5/Bn + C6|S|/sqrt(Bn))
    # < 0 for every S and Bn (the paper's mirror pushes forward for S in (-0.028, 0) at Bn 10).
    for rci in (100.0, 200.0, 2000.0):
        model = LongitudinalModel(ROBOT, uniform(rci))
        v = 1.0
        omega = (1.0 + s) * v / R_M
        ev = model.evaluate((0.0, v, omega, omega, s, s), (0.0, 0.0))
        assert ev.force_n[FRONT] < 0
        assert ev.force_n[REAR] < 0


def test_paper_form_uses_net_traction_at_the_rim_and_the_mirrored_braking_branch():
    model = LongitudinalModel(ROBOT, uniform(200.0), traction_form="paper")
    for s in (0.2, -0.2, -0.01):
        omega = (1.0 + s) / R_M if s < 0 else 1.0 / (R_M * (1.0 - s))
        ev = model.evaluate((0.0, 1.0, omega, omega, s, s), (0.0, 0.0))
        assert ev.rim_force_n == ev.force_n  # eq. 16 with mu W
        bn = ev.mobility_number[FRONT]
        # eq. 5 as printed is odd in S
        expect = friction_coefficient(s, bn) if s > 0 else -friction_coefficient(-s, bn)
        assert ev.force_n[FRONT] / ev.load_n[FRONT] == pytest.approx(expect, rel=1e-12)
    assert -friction_coefficient(0.01, static_bn(200.0)) > 0  # the mirror pushes forward there


def test_mobility_number_uses_the_dynamic_load():
    # Eq. 2 at each axle's own dynamic load, not the static one.
    model = LongitudinalModel(ROBOT, uniform(400.0))
    ev = model.evaluate((0.0, 1.0, 3.2, 3.2, 0.1, 0.1), (0.0, 0.0))
    tire = ROBOT.tire
    geometry = (tire.width_m, tire.diameter_m)
    shape = (tire.section_height_m, tire.deflection_m)
    for bn, load_n in [
        (ev.mobility_number[FRONT], ev.load_n[FRONT]),
        (ev.mobility_number[REAR], ev.load_n[REAR]),
    ]:
        assert bn == pytest.approx(
            mobility_number(400.0, *geometry, load_n / 1e3, *shape), rel=1e-12
        )
    assert ev.mobility_number[FRONT] != pytest.approx(ev.mobility_number[REAR], rel=1e-3)


def test_loads_sum_to_weight_normal_component(hill_run):
    # Eq. 14: F_zf + F_zr = m g cos(beta) with the body's pitch; round-off only.
    t = hill_run
    total_n = N_AXLE * (t.load_kn[:, FRONT] + t.load_kn[:, REAR]) * 1e3
    expect = ROBOT.mass_kg * GRAVITY_MPS2 * np.cos(np.radians(t.slope_deg))
    np.testing.assert_allclose(total_n, expect, rtol=1e-12)


def test_load_transfer_matches_eq12_with_recorded_acceleration(hill_run):
    # Eq. 12 written with dV/dt, as printed; dV/dt recorded from eq. 10. Agreement is
    # limited by the Newton tolerance on F_x (1e-9 N) times L_h/L: far below 1e-6 N.
    t = hill_run
    m, g = ROBOT.mass_kg, GRAVITY_MPS2
    beta = np.radians(t.slope_deg)
    lf, lr, lh = ROBOT.front_axle_m, ROBOT.rear_axle_m, ROBOT.cg_height_m
    fzf = (
        lh * (t.drag_n - m * g * np.sin(beta) - m * t.acceleration_mps2) + lr * m * g * np.cos(beta)
    ) / (lf + lr)
    np.testing.assert_allclose(N_AXLE * t.load_kn[:, FRONT] * 1e3, fzf, rtol=0, atol=1e-6)


def test_rear_axle_carries_more_load_while_climbing(hill_run):
    t = hill_run
    # climbing and not braking hard (a deceleration moves load to the front)
    climbing = (t.slope_deg > 5) & (t.acceleration_mps2 > -0.3)
    assert climbing.sum() > 50
    assert np.all(t.load_kn[:, REAR][climbing] > t.load_kn[:, FRONT][climbing])
    assert np.all(t.mobility_number[:, REAR][climbing] < t.mobility_number[:, FRONT][climbing])


# -- rolling resistance, coasting, towing ----------------------------------------------


@pytest.mark.parametrize("rci", [200.0, 600.0])
def test_coast_down_decelerates_at_g_times_the_motion_resistance(rci):
    # A free wheel rolls at GT = 0: for S < 0, A (e^{C3 S} - 1) + C4 = 0, so the free-
    # rolling slip is S0 = ln(1 - C4/A) / C3 < 0, and the body gets NT = -MR =
    # -(C4 + C5/Bn + C6|S0|/sqrt(Bn)): a = -(g MR + drag/m). Evaluated at the static load;
    # the load transfer of the deceleration (a few % of W between the axles) and the
    # torque that decelerates the wheels' inertia move it by ~3 %: tolerance 5 %.
    t = coast(uniform(rci), 1.0)
    bn = static_bn(rci)
    amp = CO.c1 * (1 - math.exp(-CO.c2 * bn))
    s0 = math.log(1 - CO.c4 / amp) / CO.c3
    mr = CO.c4 + CO.c5 / bn + CO.c6 * abs(s0) / math.sqrt(bn)
    drag = 0.5 * ROBOT.drag_coefficient * ROBOT.air_density_kgpm3 * ROBOT.frontal_area_m2
    w = t.time_s > 0.3  # after the contact has relaxed to its free-rolling slip
    for a, v in zip(t.acceleration_mps2[w], t.body_speed_mps[w], strict=True):
        expect = -(GRAVITY_MPS2 * mr + drag * v * v / ROBOT.mass_kg)
        assert a == pytest.approx(expect, rel=0.05)


def test_a_towed_wheel_skids_at_its_free_rolling_slip():
    # The wheel's own balance J domega/dt = -r GT W with omega = V (1 + S) / r (eq. 1,
    # braking, S steady) asks GT = -J a (1 + S) / (r^2 W): solve A (e^{C3 S} - 1) + C4 = GT
    # for S with each axle's recorded Bn and load (fixed point, two passes). Agreement
    # to a few times the slip state's error tolerance (5e-6): 1e-3 relative.
    t = coast(uniform(200.0), 1.0)
    k = -1
    for i in (FRONT, REAR):
        bn, load_n = t.mobility_number[k, i], t.load_kn[k, i] * 1e3
        amp = CO.c1 * (1 - math.exp(-CO.c2 * bn))
        expect = 0.0
        for _ in range(2):
            gt = -ROBOT.wheel_inertia_kgm2 * t.acceleration_mps2[k] * (1 + expect)
            gt /= R_M**2 * load_n
            expect = math.log(1 + (gt - CO.c4) / amp) / CO.c3
        assert expect < 0
        assert t.slip[k, i] == pytest.approx(expect, rel=1e-3)


def test_cruising_on_sand_needs_the_rolling_resistance_torque():
    # At steady speed NT = drag/W ~ 0, so GT = MR: T = r W (C4 + C5/Bn + ...) ~ 120 N m.
    t = run(terrain_preset("sandy"), SpeedProfile((0.0, 3.0), (0.0, 1.2)), 12.0)
    bn = static_bn(200.0)
    expect = R_M * ROBOT.wheel_load_kn * 1e3 * (CO.c4 + CO.c5 / bn)
    assert t.torque_nm[-1].mean() == pytest.approx(expect, rel=0.05)


@pytest.mark.parametrize("name", ["sandy", "firm", "grass"])
def test_steady_state_slip_on_flat_matches_brentq_balance(name):
    # At constant speed dV/dt = 0 and domega/dt = 0. The PI loop gives every wheel the
    # same torque T, so each axle's rim force is GT(S_i, Bn(W_i)) W_i = T / r (Brixius),
    # and the body balance is n sum NT(S_i) W_i = -F_d, with the loads of eq. 12-13 at
    # F_x = -F_d. Solved independently: brentq for each S_i given T inside brentq for T.
    # After 18 s the loop has settled to round-off; the slip states carry the
    # integrator's error-controlled local error (5e-6): 1e-4 relative on S ~ 0.002-0.03.
    terrain = terrain_preset(name)
    t = run(terrain, SpeedProfile((0.0, 3.0), (0.0, 1.5)), duration_s=18.0)
    v = 1.5
    k_drag = 0.5 * ROBOT.drag_coefficient * ROBOT.air_density_kgpm3 * ROBOT.frontal_area_m2
    fx = k_drag * v * v
    m, g, wb = ROBOT.mass_kg, GRAVITY_MPS2, ROBOT.wheelbase_m
    tire = ROBOT.tire
    rci = terrain.rci_kpa(0.0)
    loads = (
        (ROBOT.rear_axle_m * m * g - ROBOT.cg_height_m * fx) / (N_AXLE * wb),
        (ROBOT.front_axle_m * m * g + ROBOT.cg_height_m * fx) / (N_AXLE * wb),
    )
    bns = [
        float(
            mobility_number(
                rci,
                tire.width_m,
                tire.diameter_m,
                w / 1e3,
                tire.section_height_m,
                tire.deflection_m,
            )
        )
        for w in loads
    ]

    def gross(s, bn):  # physical form moving forwards (tau = 1): eq. 3 for S >= 0
        return traction_terms_scalar(s, bn, 1.0, CO)[0]

    def net(s, bn):
        return traction_terms_scalar(s, bn, 1.0, CO)[1]

    def slips(torque):
        return [
            brentq(lambda s, w=w, bn=bn: gross(s, bn) * w - torque / R_M, -0.2, 0.5, xtol=1e-15)
            for w, bn in zip(loads, bns, strict=True)
        ]

    def body(torque):
        return (
            N_AXLE * sum(net(s, bn) * w for s, w, bn in zip(slips(torque), loads, bns, strict=True))
            - fx
        )

    torque = brentq(body, 1.0, 200.0, xtol=1e-12)  # cruise needs ~124 N m on sand
    expect = slips(torque)
    assert t.slip[-1, FRONT] == pytest.approx(expect[FRONT], rel=1e-4)
    assert t.slip[-1, REAR] == pytest.approx(expect[REAR], rel=1e-4)
    assert t.torque_nm[-1, FRONT] == pytest.approx(torque, rel=1e-6)
    assert t.body_speed_mps[-1] == pytest.approx(v, rel=1e-6)


def test_cruise_slip_levels_on_the_flat_per_terrain():
    # The default robot on the flat at steady speed slips ~2.8 % on sand, 0.55 % on firm
    # soil, 0.15 % on grass (two digits).
    profile = SpeedProfile((0.0, 3.0), (0.0, 1.5))
    for name, expect in [("sandy", 0.028), ("firm", 0.0055), ("grass", 0.0015)]:
        t = run(terrain_preset(name), profile, duration_s=12.0)
        assert t.slip[:, FRONT][-1] == pytest.approx(expect, rel=0.06), name


# -- standstill, slopes, reverse ---------------------------------------------------------


@pytest.mark.parametrize("name", ["sandy", "firm", "grass", "transition"])
def test_start_from_standstill_is_finite_and_tracks(name):
    t = run(terrain_preset(name), DRIVE, duration_s=12.0)
    assert np.all(np.isfinite(t.body_speed_mps))
    assert np.all(np.isfinite(t.slip))
    assert np.all(np.abs(t.slip) <= 1.0)
    assert t.body_speed_mps.min() > -1e-6  # no roll-back at the start
    # onto sand at 1.5 m/s (transition) the motion resistance jumps by ~0.09 W per wheel
    # (0.9 m/s^2 on an axle) before the PI loop reacts: up to 0.15 m/s behind
    late = t.time_s > 4.0
    assert np.max(np.abs(t.body_speed_mps - t.reference_speed_mps)[late]) < 0.15


def test_robot_at_rest_without_torque_stays_at_rest():
    # the motion resistance fades out through V = 0, so nothing pushes a robot at rest
    t = coast(uniform(200.0), 2.0, speed_mps=0.0)
    assert np.max(np.abs(t.body_speed_mps)) < 1e-12
    assert np.max(np.abs(t.slip)) < 1e-12


def test_start_on_a_slope_it_can_climb_tracks_the_reference():
    t = run(uniform(200.0, 10.0), SpeedProfile((0.0, 3.0), (0.0, 1.0)), 8.0)
    assert t.body_speed_mps.min() > -0.05  # the contact spring takes the load at once
    assert t.body_speed_mps[-1] == pytest.approx(1.0, abs=1e-3)


def test_reverse_driving_is_the_mirror_image_of_driving_forwards():
    # On flat uniform ground the dynamics is odd under (x, V, omega, s, T) -> -(...) with
    # the axles' roles swapped (the front axle trails in reverse and takes the load of a
    # reverse acceleration); with L_f = L_r the reverse run is the forward run negated
    # with front and rear exchanged, to round-off.
    assert ROBOT.front_axle_m == ROBOT.rear_axle_m
    fwd = run(uniform(600.0), SpeedProfile((0.0, 3.0), (0.0, 1.0)), 8.0)
    rev = run(uniform(600.0), SpeedProfile((0.0, 3.0), (0.0, -1.0)), 8.0)
    for a, b in [
        (fwd.body_speed_mps, rev.body_speed_mps),
        (fwd.wheel_speed_radps, rev.wheel_speed_radps[:, ::-1]),
        (fwd.slip, rev.slip[:, ::-1]),
        (fwd.torque_nm, rev.torque_nm[:, ::-1]),
    ]:
        np.testing.assert_allclose(b, -a, rtol=1e-9, atol=1e-12)
    assert rev.body_speed_mps[-1] == pytest.approx(-1.0, abs=1e-3)


def test_braking_to_a_stop_brakes_with_negative_slip():
    t = run(uniform(600.0), SpeedProfile((0.0, 1.0, 3.0), (2.0, 2.0, 0.0)), 6.0, speed_mps=2.0)
    braking = (t.time_s > 1.2) & (t.time_s < 2.8)
    assert np.all(t.force_n[braking] < 0)
    assert abs(t.body_speed_mps[-1]) < 0.02


def test_driving_onto_a_slope_tilts_the_body_over_one_wheelbase():
    # The pitch comes from the heights under the axles: it ramps from 0 to 15 deg while
    # the axles cross the foot (x from 3 - L_f to 3 + L_r), and the acceleration has no
    # step of g sin(15 deg) = 2.5 m/s^2 between samples (open loop, constant torque).
    hill = TerrainProfile((TerrainSegment(0.0, 600.0, 0.0), TerrainSegment(3.0, 600.0, 15.0)))
    t = coast(hill, 4.0, speed_mps=1.5, torque_nm=400.0)
    on_ramp = (t.position_m > 3.0 - ROBOT.front_axle_m) & (t.position_m < 3.0 + ROBOT.rear_axle_m)
    assert on_ramp.sum() > 20
    pitch = t.slope_deg[on_ramp]
    assert pitch.min() >= 0
    assert pitch.max() <= 15.0
    assert np.all(np.diff(pitch) > 0)
    assert np.max(np.abs(np.diff(t.acceleration_mps2[t.time_s > 0.2]))) < 0.2


# -- the drive ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", scenario_names())
def test_no_wheel_exceeds_the_drive_envelope_in_any_preset(name):
    t = simulate(load_scenario(name)).trajectory
    w = np.abs(t.wheel_speed_radps)
    assert w.max() <= ROBOT.max_wheel_speed_radps
    cap = torque_limit_nm(w, ROBOT.max_wheel_torque_nm, ROBOT.max_wheel_power_w, 1e9)
    assert np.all(np.abs(t.torque_nm) <= cap + 1e-9)


def test_speed_controller_saturates_without_winding_up():
    # A 2 m/s step asks for far more than the drive gives on firm soil: the torque is
    # the envelope (peak torque at low speed), and with conditional integration the
    # overshoot is that of the unsaturated PI loop (~14 %), not a wound-up integrator.
    t = run(uniform(600.0), SpeedProfile((0.0, 0.01), (0.0, 2.0)), duration_s=6.0)
    assert np.isclose(t.torque_nm[:20, FRONT], ROBOT.max_wheel_torque_nm).any()
    assert t.body_speed_mps.max() < 2.0 * 1.2


def test_potential_energy_is_the_potential_of_the_pitch_force():
    # d/dx [m g (Z(x + L_f) - Z(x - L_r)) / L] = m g sin(beta) with the pitch the model
    # uses: a central difference (step 1e-4 m on a piecewise-quadratic Z, exact away
    # from kinks) against the recorded pitch.
    hill = TerrainProfile((TerrainSegment(0.0, 600.0, 0.0), TerrainSegment(3.0, 600.0, 15.0)))
    model = LongitudinalModel(ROBOT, hill)
    for x in (1.0, 2.9, 3.3, 5.0):
        h = 1e-4
        dpe = (model.potential_energy_j(x + h) - model.potential_energy_j(x - h)) / (2 * h)
        pitch = model.evaluate((x, 1.0, 3.0, 3.0, 0.0, 0.0), (0.0, 0.0)).slope_rad
        assert dpe == pytest.approx(ROBOT.mass_kg * GRAVITY_MPS2 * math.sin(pitch), abs=1e-6)


# -- a tabulated Bekker-Wong ground law ---------------------------------------------------

# Ding et al. (2011)'s smooth wheel on the published Ding soil (models.bekker's example)
DING = BekkerSoil(1.10, 15.6, 2407.4, 0.25, 31.9, 0.011)
DING_WHEEL = BekkerGround(DING, 0.15735, 0.165, 0.080)


@pytest.fixture(scope="module")
def bekker_climb():
    # a steady climb at 1 m/s up 4 deg (level start, then the slope)
    terrain = TerrainProfile((TerrainSegment(0.0, 200.0, 0.0), TerrainSegment(2.0, 200.0, 4.0)))
    profile = SpeedProfile((0.0, 2.0, 14.0), (0.0, 1.0, 1.0))
    return run(terrain, profile, 14.0, traction_table=DING_WHEEL.table(ROBOT))


def test_a_steady_climb_on_a_bekker_table_balances_the_body_with_bekkers_drawbar_pull(
    bekker_climb,
):
    # sum of DP = m g sin(beta) - F_d + m dV/dt, the DP of each axle from models.bekker
    # at its recorded slip and load (the wheel mapped as the table maps it), dV/dt by
    # differences of the recorded speed: independent of the table and the integrator
    t = bekker_climb
    late = slice(-300, None, 25)
    slip, load_kn = t.slip[late], t.load_kn[late]
    test_load = DING_WHEEL.load_kn * load_kn / ROBOT.wheel_load_kn
    dp = wheel_forces(slip, test_load, DING_WHEEL.radius_m, DING_WHEEL.width_m, DING)
    pull_n = N_AXLE * np.sum(as_float(dp.drawbar_pull_ratio) * load_kn * 1e3, axis=1)
    m = ROBOT.mass_kg
    accel = np.gradient(t.body_speed_mps, t.time_s)[late]
    beta = np.radians(t.slope_deg[late])
    need_n = m * GRAVITY_MPS2 * np.sin(beta) - t.drag_n[late] + m * accel
    assert np.all(slip > 0.01)
    np.testing.assert_allclose(pull_n, need_n, rtol=5e-4)  # the table: ~1e-4 of DP/W


def test_a_drive_on_a_bekker_table_keeps_its_energy_balance(bekker_climb):
    assert bekker_climb.energy_balance().relative_residual < 1e-4


def test_the_body_force_of_a_bekker_table_is_its_drawbar_pull_at_the_dynamic_load():
    table = DING_WHEEL.table(ROBOT)
    model = LongitudinalModel(ROBOT, uniform(200.0), traction_table=table)
    v, omega = 1.0, 3.4
    s = 1.0 - v / (R_M * omega)
    ev = model.evaluate((0.0, v, omega, omega, s, s), (0.0, 0.0))
    for i in (FRONT, REAR):
        load = ev.load_n[i]
        assert ev.force_n[i] / load == pytest.approx(table_value_of(s, load, NET, table.flat)[0])
        assert ev.rim_force_n[i] / load == pytest.approx(
            table_value_of(s, load, GROSS, table.flat)[0]
        )


def test_a_table_law_with_the_paper_form_is_an_input_error():
    with pytest.raises(InputError, match="physical"):
        LongitudinalModel(
            ROBOT, uniform(200.0), traction_form="paper", traction_table=DING_WHEEL.table(ROBOT)
        )
