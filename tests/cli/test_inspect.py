"""``terratrac inspect`` on the example bag: the command it suggests runs as printed."""

from __future__ import annotations

import shlex
from pathlib import Path

import terratrac
from cli_helpers import run_cli
from io_bag_helpers import write_positions_bag

BAG = Path(terratrac.__file__).parent / "data" / "example_bag"
LASER_HEIGHT_M = 0.35  # scripts/make_example_bag.py: the laser over undisturbed ground


def _suggested(out: str) -> list[str]:
    (line,) = [line for line in out.splitlines() if line.startswith("suggested: ")]
    return shlex.split(line.removeprefix("suggested: "))


def test_the_suggested_command_for_the_example_bag_runs(capsys, tmp_path: Path) -> None:
    argv = _suggested(run_cli(capsys, "inspect", BAG).out)
    assert argv[:2] == ["terratrac", "estimate"]
    argv[argv.index("--out") + 1] = str(tmp_path / "est.csv")
    result = run_cli(capsys, *argv[1:])
    assert result.code == 0, result.err
    assert (tmp_path / "est.csv").exists()


def test_the_suggested_command_gives_the_range_topic_its_offset(capsys) -> None:
    argv = _suggested(run_cli(capsys, "inspect", BAG).out)
    assert "--map" in argv
    assert "sinkage=/sinkage_laser" in argv  # a sensor_msgs/Range: a distance to the ground
    assert float(argv[argv.index("--sinkage-offset-m") + 1]) == LASER_HEIGHT_M


def test_the_json_summary_has_the_suggested_offset(capsys) -> None:
    data = run_cli(capsys, "inspect", BAG, "--json").json()
    assert data["suggested_sinkage_offset_m"] == LASER_HEIGHT_M


def test_the_suggested_command_of_a_bag_with_a_fix_maps_it_as_gps(capsys, tmp_path: Path) -> None:
    argv = _suggested(run_cli(capsys, "inspect", write_positions_bag(tmp_path / "bag")).out)
    assert "gps=/fix" in argv
    argv[argv.index("--out") + 1] = str(tmp_path / "est.csv")
    result = run_cli(capsys, *argv[1:])
    assert result.code == 0, result.err
    assert "lat_deg" in (tmp_path / "est.csv").read_text().splitlines()[0]


def test_an_odometry_gets_a_note_on_its_origin(capsys, tmp_path: Path) -> None:
    out = run_cli(capsys, "inspect", write_positions_bag(tmp_path / "bag")).out
    (note,) = [line for line in out.splitlines() if "--odom-origin" in line]
    assert "--map position=/odom --odom-origin E,N,HEADING_DEG" in note


def test_the_example_bag_gets_no_position_key_or_note(capsys) -> None:
    out = run_cli(capsys, "inspect", BAG).out  # a TwistStamped speed: no pose, no fix
    assert "gps=" not in out
    assert "--odom-origin" not in out
