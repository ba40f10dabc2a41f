"""The ``./sail paper`` command, run in-process through ``main(argv)``.

References: the paper's tables (PAPER_TABLE1/2 in paper_cli.py) and the key layout of
``--json`` that scripts read.
"""

import json
import math

import pytest
from numpy.testing import assert_allclose

from sail_tools import paper_cli
from sail_tools.cli import exit_status

T1_KEYS = {"sector_angle_rad", "turn_time_s", "energy_j", "spin_rate_change_rad_s"}
T2_KEYS = {"sector_angle_rad", "control_time_s", "turn_time_s", "energy_j"}


def run_json(capsys, *argv):
    assert paper_cli.main(["--json", *argv]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_layout_with_the_paper_values(capsys):
    report = run_json(capsys)
    assert set(report) == {"table1", "table2", "film"}
    assert len(report["table1"]) == 3 and len(report["table2"]) == 3
    for row, paper in zip(report["table1"], paper_cli.PAPER_TABLE1):
        assert T1_KEYS <= set(row)
        assert row["paper"] == paper
        # Paper, Table 1: times agree to 0.1 %.
        assert_allclose(row["turn_time_s"], paper["turn_time_s"], rtol=1e-3)
        assert_allclose(row["deviation"]["turn_time_s"],
                        row["turn_time_s"] / paper["turn_time_s"] - 1, rtol=1e-12)
    for row, paper in zip(report["table2"], paper_cli.PAPER_TABLE2):
        assert T2_KEYS <= set(row)
        assert row["paper"] == paper
        assert_allclose(row["energy_j"], paper["energy_j"], rtol=0.05)  # paper, Table 2
    film = report["film"]
    assert film["paper"] == {"edge_ratio_max": 2e-4}          # paper, text after eq (6)
    assert_allclose(film["edge_angle_rad"], 9.5540425e-05, rtol=1e-7)  # eq (6), test_film
    assert film["edge_ratio"] < 2e-4


def test_set_removes_the_paper_object(capsys):
    report = run_json(capsys, "--set", "switching_power_w_m2=14")
    for row in report["table1"] + report["table2"]:
        assert "paper" not in row and "deviation" not in row
    assert "paper" not in report["film"]
    # Eq (21): doubling w_s doubles the energy; the times do not change.
    assert_allclose(report["table1"][0]["energy_j"], 2 * 4468392.84, rtol=1e-8)


def test_set_sector_angle_gives_one_row(capsys):
    report = run_json(capsys, "--set", "sector_angle_rad=pi/3")
    assert [r["sector_angle_rad"] for r in report["table1"]] == [math.pi / 3]
    # T ~ lambda^-1/2 (test_turns): 677.3017 s * sqrt(3) at lambda = pi/3.
    assert_allclose(report["table1"][0]["turn_time_s"], 677.3017226 * math.sqrt(3), rtol=1e-8)


def test_params_file(tmp_path, capsys):
    path = tmp_path / "p.yaml"
    path.write_text("turn_angle_rad: 0.5\n")
    report = run_json(capsys, "--params", str(path))
    assert "paper" not in report["table1"][0]
    assert report["table1"][0]["turn_time_s"] < 677.0


@pytest.mark.parametrize("argv,key", [
    (["--set", "hub_radius_m=30"], "hub_radius_m"),
    (["--set", "no_such_key=1"], "no_such_key"),
    (["--set", "poisson_ratio=abc"], "poisson_ratio"),
])
def test_bad_set_exits_2_naming_the_key(capsys, argv, key):
    assert exit_status(paper_cli.main, argv) == 2
    captured = capsys.readouterr()
    assert key in captured.err and captured.out == ""


def test_missing_params_file_exits_2(tmp_path, capsys):
    assert exit_status(paper_cli.main, ["--params", str(tmp_path / "none.yaml")]) == 2
    assert "none.yaml" in capsys.readouterr().err


def test_text_output_has_the_three_sections(capsys):
    assert paper_cli.main([]) == 0
    out = capsys.readouterr().out
    assert "Table 1" in out and "Table 2" in out and "Film shape" in out
    assert "677.0 / 677.3 / +0.0%" in out                       # paper / ours / dev


def test_film_figure_is_written(tmp_path, capsys):
    assert paper_cli.main(["--figure", "film", "--output", str(tmp_path)]) == 0
    png = tmp_path / "film_shape.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(png) in capsys.readouterr().out
