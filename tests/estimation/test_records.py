"""Tests of the settings records and the streamed buffers (:mod:`terratrac.estimation.records`)."""

from __future__ import annotations

import numpy as np
import pytest

from terratrac.estimation import EstimatorConfig, output_stage, sinkage_step, torque_step
from terratrac.estimation.records import gather, pack, part1, part2, part3, shared_settings
from terratrac.robot import load_robot


def test_a_slot_left_out_is_refused():
    with pytest.raises(ValueError, match=r"slots \[1\] not given"):
        pack(2, {0: 1.0})


def test_a_slot_outside_the_record_is_refused():
    with pytest.raises(ValueError, match=r"\[2\] outside it"):
        pack(2, {0: 1.0, 1: 2.0, 2: 3.0})


def test_the_shared_slots_come_first_in_every_routes_record():
    robot = load_robot("default")
    shared = shared_settings(robot, EstimatorConfig(), robot.tire.coefficients)
    assert sorted(shared) == list(range(output_stage.N_SHARED_SETTINGS))
    assert min(sinkage_step.FORGETTING, torque_step.WALK) == output_stage.N_SHARED_SETTINGS


def test_gathered_records_are_views_of_one_buffer():
    flat, _, (a, b) = gather([np.arange(3.0), np.ones((2, 2))])
    b[1, 0] = 7.0
    a[0] = -1.0
    assert flat.tolist() == [-1.0, 1.0, 2.0, 1.0, 1.0, 7.0, 1.0]


def test_each_part_of_a_buffer_is_its_record_as_gathered():
    records = [np.arange(2.0), np.arange(6.0).reshape(2, 3), np.arange(24.0).reshape(2, 3, 4)]
    flat, layout, _ = gather(records)
    parts = [part1(flat, layout, 0), part2(flat, layout, 1), part3(flat, layout, 2)]
    assert all(
        np.array_equal(p, r) and p.shape == r.shape for p, r in zip(parts, records, strict=True)
    )
