"""The active slip probe: past the peak on one axle, the speed held, traction control between."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terratrac.errors import InputError
from terratrac.models.arrays import as_float
from terratrac.models.axle import FRONT, REAR
from terratrac.models.brixius import traction_peak
from terratrac.simulation import Scenario, load_scenario, scenario_from_dict, simulate
from terratrac.simulation.controllers import run
from terratrac.simulation.probe import ProbeConfig, ProbeController, ramp_for_duration
from terratrac.simulation.scenario import SimulationResult
from terratrac.simulation.traction_control import TractionController

SPEED_TOLERANCE_MPS = 0.05
"""How closely the other axle holds the speed under a probe on flat sand (0.03 measured)."""


def _flat_sand() -> Scenario:
    return scenario_from_dict(
        {
            "name": "flat_sand",
            "duration_s": 18.0,
            "seed": 3,
            "speed_profile": {"time_s": [0.0, 3.0], "speed_mps": [0.0, 1.2]},
            "terrain": {"segments": [{"start_m": 0.0, "rci_kpa": 200.0}]},
        }
    )


@pytest.fixture(scope="module")
def probed() -> tuple[ProbeController, SimulationResult]:
    scenario = _flat_sand()
    controller = ProbeController.for_probe(scenario, ProbeConfig(), record=True)
    return controller, simulate(scenario, controller=controller)


def _under(result: SimulationResult, start_s: float, end_s: float) -> np.ndarray:
    t = result.trajectory.time_s
    return (t >= start_s - 1e-9) & (t < end_s - 1e-9)


def test_probes_take_turns_on_the_axles_at_the_period(probed) -> None:
    controller, _ = probed
    assert [(w.start_s, w.end_s, w.axle) for w in controller.windows] == [
        (5.0, 7.5, FRONT),
        (15.0, 17.5, REAR),
    ]


def test_the_probed_axle_goes_past_the_true_peak_to_the_depth(probed) -> None:
    controller, result = probed
    tr = result.trajectory
    depth = controller.probe.depth
    # the models' exact peak at the true soil and the axle's dynamic load (eq. 2, 5)
    slip_peak = as_float(
        traction_peak(tr.mobility_number, result.scenario.robot.tire.coefficients).slip_peak
    )
    for window in controller.windows:
        under = _under(result, window.start_s, window.end_s)
        held = _under(result, window.start_s + controller.probe.ramp_s + 0.1, window.end_s)
        slip = tr.slip[:, window.axle]
        assert slip[under].max() > slip_peak[under, window.axle].max()
        assert slip[held].min() > depth - 0.03
        assert slip[held].mean() == pytest.approx(depth, abs=0.01)


def test_the_speed_is_held_during_a_probe_on_flat_sand(probed) -> None:
    controller, result = probed
    tr = result.trajectory
    for window in controller.windows:
        under = _under(result, window.start_s, window.end_s)
        error = np.abs(tr.body_speed_mps[under] - tr.reference_speed_mps[under])
        assert error.max() < SPEED_TOLERANCE_MPS
        other = REAR if window.axle == FRONT else FRONT
        assert tr.torque_nm[under, other].min() < 0.0  # it brakes against the probed axle


def test_between_probes_the_torques_are_traction_controls(probed) -> None:
    controller, _ = probed
    outside = [s for s in controller.probe_history if s.probed_axle is None]
    inside = [s for s in controller.probe_history if s.probed_axle is not None]
    assert len(inside) == 500  # two probes of 2.5 s at 100 Hz
    assert all(s.torque_nm == s.traction_nm for s in outside)
    assert any(s.torque_nm != s.traction_nm for s in inside)


def test_before_the_first_probe_the_run_is_traction_controls(probed) -> None:
    controller, result = probed
    scenario = result.scenario
    traction = simulate(scenario, controller=TractionController.for_scenario(scenario))
    before = result.trajectory.time_s < controller.windows[0].start_s - 1e-9
    for name in ("body_speed_mps", "torque_nm", "slip"):
        np.testing.assert_array_equal(
            getattr(result.trajectory, name)[before], getattr(traction.trajectory, name)[before]
        )


def test_traction_control_resumes_after_a_probe(probed) -> None:
    controller, result = probed
    tr = result.trajectory
    end = controller.windows[0].end_s
    after = _under(result, end + 1.0, controller.windows[1].start_s)
    slip_peak = as_float(
        traction_peak(tr.mobility_number, result.scenario.robot.tire.coefficients).slip_peak
    )
    assert np.all(tr.slip[after] < slip_peak[after])
    assert np.abs(tr.body_speed_mps[after] - 1.2).max() < 0.01


def test_a_probe_run_from_standstill_is_stable() -> None:
    scenario = load_scenario("sandy_launch")  # at rest, then full throttle
    controller = ProbeController.for_probe(scenario, ProbeConfig(first_s=1.0, period_s=3.0))
    result = simulate(scenario, controller=controller)
    tr = result.trajectory
    assert not tr.immobilised
    assert np.all(np.isfinite(tr.body_speed_mps))
    assert len(controller.windows) >= 2
    assert tr.slip.max() < 0.9
    assert tr.body_speed_mps[-1] > 2.5  # on its way to the 3 m/s of the step
    assert tr.energy_balance().relative_residual < 1e-3


def test_run_drives_the_probe_controller() -> None:
    scenario = _flat_sand().with_overrides(duration_s=7.5)
    result = run(scenario, "probe", probe=ProbeConfig(depth=0.5))
    held = _under(result, 7.1, 7.5)  # the ramp of 5-7 s done
    assert result.trajectory.slip[held, FRONT].mean() == pytest.approx(0.5, abs=0.01)


def test_a_probe_ends_when_the_speed_reference_changes_and_waits_for_the_cruise() -> None:
    # flat sand at 1.2 m/s, a speed-up to 1.8 m/s over 6-8 s: the probe of 5 s stops
    # at 6 s, and the next one, due at 7.6 s, waits for the cruise at 8 s
    scenario = scenario_from_dict(
        {
            "name": "speed_up",
            "duration_s": 9.0,
            "seed": 3,
            "speed_profile": {"time_s": [0.0, 3.0, 6.0, 8.0], "speed_mps": [0.0, 1.2, 1.2, 1.8]},
            "terrain": {"segments": [{"start_m": 0.0, "rci_kpa": 200.0}]},
        }
    )
    controller = ProbeController.for_probe(scenario, ProbeConfig(period_s=2.6))
    simulate(scenario, controller=controller)
    windows = [(w.start_s, w.end_s) for w in controller.windows]
    assert windows == [(5.0, 6.0), (8.0, math.inf)]


@pytest.mark.parametrize(
    ("duration_s", "ramp_s"),
    [
        (2.5, 2.0),  # the defaults
        (4.0, 2.0),  # longer: the default ramp, a longer hold
        (1.2, 0.7),  # shorter: the default 0.5 s hold kept
        (0.6, 0.3),  # shorter still: half the probe
    ],
)
def test_a_probes_ramp_for_its_length_keeps_the_default_hold(
    duration_s: float, ramp_s: float
) -> None:
    assert ramp_for_duration(duration_s) == pytest.approx(ramp_s)


@pytest.mark.parametrize(
    ("settings", "words"),
    [
        ({"depth": 1.0}, "depth must be in (0, 1)"),
        ({"duration_s": 0.0}, "duration_s must be positive"),
        ({"ramp_s": 3.0}, "ramp_s must be in (0, duration_s]"),
        ({"cruise_accel_mps2": -0.1}, "cruise_accel_mps2 must be >= 0"),
        ({"period_s": 1.0}, "period_s must exceed duration_s"),
        ({"axle": "left"}, "axle must be alternate, front or rear"),
        ({"min_speed_mps": math.nan}, "min_speed_mps must be positive"),
    ],
)
def test_bad_probe_settings_name_the_field(settings: dict[str, object], words: str) -> None:
    with pytest.raises(InputError, match=words.replace("(", r"\(").replace(")", r"\)")):
        ProbeConfig(**settings)  # type: ignore[arg-type]
