"""``./sail trade`` and ``./sail paper --figure``: the numbers behind the pictures, and
that the pictures are written. References: the paper core (Tables 1 and 2 rows) and the
paper's Tables 1 and 2 (paper_cli.PAPER_TABLE1/2)."""

import json
import math

import pytest

from sail_core.params import SailParameters
from sail_tools import paper_cli, trade
from sail_tools.cli import exit_status

PNG = b"\x89PNG\r\n\x1a\n"
SCALING_REL = 2e-3     # eq (7): time exactly as lambda^-1/2; RK4 with 1 s steps, cut at the target
PAPER_TIME_REL = 1e-3  # Table 1 turn times, ours against the paper's (docs: within 0.04 %)


@pytest.fixture(scope="module")
def rows():
    return trade.trade_rows(SailParameters(), points=4)   # pi/4, pi/2, 3pi/4, pi


def test_grid_holds_the_papers_angles_and_their_rows(rows):
    assert [r["sector_angle_rad"] for r in rows] == pytest.approx(
        [math.pi / 4, math.pi / 2, 3 * math.pi / 4, math.pi], rel=1e-15)
    by_lambda = {round(r["sector_angle_rad"], 12): r for r in rows}
    for paper in paper_cli.PAPER_TABLE1:
        got = by_lambda[round(paper["sector_angle_rad"], 12)]["without_flywheel"]
        assert got["turn_time_s"] == pytest.approx(paper["turn_time_s"], rel=PAPER_TIME_REL)


def test_time_falls_and_energy_rises_with_lambda(rows):
    for key in ("without_flywheel", "with_flywheel"):
        times = [r[key]["turn_time_s"] for r in rows]
        energies = [r[key]["energy_j"] for r in rows]
        assert times == sorted(times, reverse=True) and len(set(times)) == 4, key
        assert energies == sorted(energies) and len(set(energies)) == 4, key


def test_without_flywheel_time_scales_as_lambda_to_minus_one_half(rows):
    t = [r["without_flywheel"]["turn_time_s"] for r in rows]
    assert t[0] / t[3] == pytest.approx(2.0, rel=SCALING_REL)          # (pi/4 / pi)^-1/2
    assert t[1] / t[3] == pytest.approx(math.sqrt(2.0), rel=SCALING_REL)


def test_trade_cli_writes_the_figure_and_json(tmp_path, capsys):
    assert trade.main(["--points", "2", "--json", "--output", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["rows"]) == 2
    assert (tmp_path / "trade.png").read_bytes()[:8] == PNG


def test_trade_cli_names_bad_input(tmp_path, capsys):
    assert exit_status(trade.main, ["--points", "0", "--output", str(tmp_path)]) == 2
    assert "--points = 0" in capsys.readouterr().err
    assert exit_status(trade.main, ["--set", "film_radius_m=-1", "--output", str(tmp_path)]) == 2
    assert "film_radius_m" in capsys.readouterr().err


def test_paper_figure_writes_fig2_and_the_tables_chart(tmp_path, capsys):
    assert paper_cli.main(["--figure", "--output", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for name in ("film_shape.png", "paper_tables.png"):
        assert (tmp_path / name).read_bytes()[:8] == PNG
        assert str(tmp_path / name) in out


# -- the front (--front) ------------------------------------------------------------

FRONT_TURN_RAD = 0.1         # small, so that the shootings take seconds


@pytest.fixture(scope="module")
def front():
    return trade.front_rows(SailParameters(), FRONT_TURN_RAD, sectors_rad=(math.pi / 2, math.pi),
                            coast_fractions=(0.5,), cases=(("paper", False),))


def test_the_front_holds_a_bang_bang_and_a_coast_turn_per_sector(front):
    assert [(r["sector_angle_rad"], r["coast_s"] > 0.0) for r in front] == [
        (math.pi / 2, False), (math.pi / 2, True), (math.pi, False), (math.pi, True)]
    p = SailParameters()
    for r in front:
        # Eq (21): the sector's area switched while it accelerates and brakes, none in
        # the coast (the paper model switches the sector's annulus, lambda/2 (R_f^2 - R_h^2)).
        area_m2 = r["sector_angle_rad"] / 2.0 * (p.film_radius_m ** 2 - p.hub_radius_m ** 2)
        assert r["energy_j"] == pytest.approx(
            p.switching_power_w_m2 * area_m2 * (r["accelerate_s"] + r["brake_s"]), rel=1e-9)
        assert r["time_s"] == pytest.approx(r["accelerate_s"] + r["coast_s"] + r["brake_s"],
                                            rel=1e-12)
    # Per sector, coasting is slower and cheaper than bang-bang; the wider sector's
    # bang-bang turn is the fastest of all (eq 7: torque grows with lambda).
    for bang, coast in (front[0:2], front[2:4]):
        assert coast["time_s"] > bang["time_s"] and coast["energy_j"] < bang["energy_j"]
    assert min(front, key=lambda r: r["time_s"]) is front[2] and front[2]["pareto"]


def test_the_front_marks_exactly_the_unbeaten_points(front):
    for a in front:
        beaten = any(b["time_s"] <= a["time_s"] and b["energy_j"] <= a["energy_j"]
                     and (b["time_s"], b["energy_j"]) != (a["time_s"], a["energy_j"])
                     for b in front)
        assert a["pareto"] is (not beaten)


def test_trade_cli_writes_the_front_figure_and_json(tmp_path, capsys, monkeypatch, front):
    asked = []
    monkeypatch.setattr(trade, "front_rows", lambda params, turn_rad: asked.append(turn_rad)
                        or front)
    assert trade.main(["--points", "2", "--front", "--front-turn-rad", "0.1", "--json",
                       "--output", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert asked == [0.1] and out["front"] == front
    assert (tmp_path / "front.png").read_bytes()[:8] == PNG


@pytest.mark.parametrize("value", ["0", "-1", "1.6", "nan"])
def test_trade_cli_names_a_bad_front_turn(tmp_path, capsys, value):
    assert exit_status(trade.main, ["--front", "--front-turn-rad", value,
                                    "--output", str(tmp_path)]) == 2
    assert "--front-turn-rad" in capsys.readouterr().err
