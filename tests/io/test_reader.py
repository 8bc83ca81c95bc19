"""Opening and reading a drive log of any format: four-wheel and torque logs in CSV and Parquet,
the log contract's one-line errors and its near misses."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cli_helpers import write_table
from terratrac.errors import InputError
from terratrac.io import log_layout, open_log, read_log
from terratrac.models.axle import WHEEL_POSITIONS, wheel_column


def _four_wheel_table(
    positions: tuple[str, ...], n: int = 300, seed: int = 4
) -> dict[str, np.ndarray]:
    """Torque-only wheels (no sinkage): speeds, torque, a current on one wheel, loads."""
    rng = np.random.default_rng(seed)
    table = {
        "time_s": np.arange(n) * 0.01,
        "body_speed_mps": rng.uniform(0.5, 1.5, n),
        "body_accel_mps2": rng.normal(0.0, 0.3, n),
        "pitch_deg": rng.normal(2.0, 1.0, n),
    }
    for k, position in enumerate(positions):
        table[wheel_column("wheel_speed_radps", position)] = rng.uniform(1.5, 5.0, n)
        table[wheel_column("wheel_torque_nm", position)] = rng.normal(80.0 + 10 * k, 15.0, n)
        table[wheel_column("wheel_load_kn", position)] = rng.uniform(2.0, 3.0, n)
    table[wheel_column("motor_current_a", positions[0])] = rng.uniform(5.0, 20.0, n)
    table["true_mu_peak"] = rng.uniform(0.3, 0.6, n)  # an extra column, carried through
    # sensor faults pass through as they are
    table[wheel_column("wheel_torque_nm", positions[-1])][[5, 6]] = [np.nan, np.inf]
    return table


SUBSETS = [WHEEL_POSITIONS, ("fl",), ("fr", "rr"), ("rl", "fr", "fl")]


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
@pytest.mark.parametrize("positions", SUBSETS, ids="-".join)
def test_four_wheel_torque_log_reads_back_exactly(
    tmp_path: Path, suffix: str, positions: tuple[str, ...]
) -> None:
    table = _four_wheel_table(positions)
    path = tmp_path / f"run{suffix}"
    write_table(path, table)  # CSV with repr floats: exact
    back = read_log(path)
    assert list(back) == list(table)
    for name, values in table.items():
        np.testing.assert_array_equal(back[name], values, err_msg=name)
    layout = log_layout(open_log(path).columns)
    assert layout.wheels == tuple(p for p in WHEEL_POSITIONS if p in positions)
    assert all(w.routes == ("torque",) for w in layout.per_wheel)
    assert all(w.slip_from_speeds for w in layout.per_wheel)
    assert layout.body == ("body_speed_mps", "body_accel_mps2", "pitch_deg")


def test_chunks_of_a_four_wheel_log_match_one_read(tmp_path: Path) -> None:
    table = _four_wheel_table(WHEEL_POSITIONS, n=1003)
    path = tmp_path / "run.csv"
    write_table(path, table)
    chunks = list(open_log(path, chunk_rows=100))
    assert [len(c) for c in chunks] == [100] * 10 + [3]
    for name, values in table.items():
        np.testing.assert_array_equal(np.concatenate([c.columns[name] for c in chunks]), values)


def test_text_in_a_per_wheel_column_is_bad_input(write_csv) -> None:
    # a known column must be numeric; an unknown one with text would be carried through
    path = write_csv("time_s,slip_fl,wheel_torque_nm_fl\n0,0.1,12\n0.01,0.1,abc\n")
    with pytest.raises(InputError) as info:
        read_log(path)
    assert "line 3" in str(info.value)
    assert "wheel_torque_nm_fl" in str(info.value)


# -- the contract's one-line errors ----------------------------------------------


@pytest.mark.parametrize(
    ("header", "expected"),
    [
        pytest.param(
            "time_s,body_speed_mps,wheel_speed_radps_fl,wheel_torque_nm_fl,wheel_speed_radps_fr",
            "wheel fr: missing column 'sinkage_m_fr': a wheel needs its sinkage (sinkage_m_fr) "
            "or its torque (wheel_torque_nm_fr or motor_current_a_fr)",
            id="wheel-without-route",
        ),
        pytest.param(
            "time_s,body_speed_mps,wheel_speed_radps_fl,wheel_torqe_nm_fl",
            "wheel fl: missing column 'wheel_torque_nm_fl' (did you mean 'wheel_torqe_nm_fl'?)",
            id="misspelt-torque",
        ),
        pytest.param(
            "time_s,slip,sinkage_m,sinkage_m_fl",
            "mixes one-wheel columns ('slip') with per-wheel columns ('sinkage_m_fl')",
            id="mixed-one-quantity",
        ),
        pytest.param(
            "time_s,wheel_torque_nm,body_speed_mps,wheel_speed_radps,slip_rr,sinkage_m_rr",
            "mixes one-wheel columns ('wheel_torque_nm') with per-wheel columns ('slip_rr')",
            id="mixed-kinds",
        ),
        pytest.param(
            "time_s,wheel_torque_nm_rl,body_speed_mps",
            "wheel rl: missing column 'wheel_speed_radps_rl' "
            "(give wheel_speed_radps_rl and body_speed_mps, or slip_rl)",
            id="wheel-without-slip",
        ),
        pytest.param(
            "time_s,wheel_torque_nm_rl,wheel_speed_radps_rl,body_sped_mps",
            "wheel rl: missing column 'body_speed_mps' (did you mean 'body_sped_mps'?)",
            id="misspelt-body-speed",
        ),
        pytest.param(
            "t,wheel_torque_nm_fl,slip_fl",
            "missing column 'time_s'",
            id="no-time",
        ),
    ],
)
@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_bad_layout_is_one_line_naming_the_wheel(
    tmp_path: Path, header: str, expected: str, suffix: str
) -> None:
    names = header.split(",")
    path = tmp_path / f"run{suffix}"
    write_table(path, {name: np.arange(3.0) for name in names})
    with pytest.raises(InputError) as info:
        open_log(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert expected in message
    assert "\n" not in message


def test_unvalidated_open_takes_any_numeric_table(tmp_path: Path) -> None:
    path = tmp_path / "run.csv"
    write_table(path, {"time_s": np.arange(3.0), "wheel_speed_radps_fl": np.arange(3.0)})
    assert read_log(path, validate=False)["wheel_speed_radps_fl"].tolist() == [0.0, 1.0, 2.0]


# -- near misses that still make a valid log --------------------------------------


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_misspelt_column_beside_a_working_route_is_a_warning(tmp_path: Path, suffix: str) -> None:
    # sinkage_m_fl is a route, so the log is valid; the torque route is silently lost
    names = ["time_s", "slip_fl", "sinkage_m_fl", "wheel_torqe_nm_fl", "motor_current_ma_fl"]
    path = tmp_path / f"run{suffix}"
    write_table(path, {name: np.arange(3.0) for name in names})
    reader = open_log(path)
    assert reader.warnings == (
        f"{path}: column 'wheel_torqe_nm_fl' is not one terratrac reads (did you mean "
        "'wheel_torque_nm_fl'?); it is carried through unchanged",
        f"{path}: column 'motor_current_ma_fl' is not one terratrac reads (did you mean "
        "'motor_current_a_fl'?); it is carried through unchanged",
    )
    assert "wheel_torqe_nm_fl" in read_log(path)


@pytest.mark.parametrize(
    "extra",
    ["true_slip", "true_wheel_torque_nm_fl", "true_body_speed_mps", "wheel_torque_nm_fl_raw"],
)
def test_truth_and_raw_columns_are_not_taken_for_misspellings(tmp_path: Path, extra: str) -> None:
    path = tmp_path / "run.csv"
    write_table(
        path, {name: np.arange(3.0) for name in ["time_s", "slip_fl", "sinkage_m_fl", extra]}
    )
    assert open_log(path).warnings == ()


def test_an_odometry_origin_on_a_csv_log_is_refused(tmp_path: Path) -> None:
    from terratrac.io.bag_positions import OdomOrigin

    path = tmp_path / "run.csv"
    write_table(path, _four_wheel_table(("fl",), n=10))
    with pytest.raises(InputError, match="applies to ROS 2 bags with a nav_msgs/Odometry"):
        open_log(path, odom_origin=OdomOrigin())
