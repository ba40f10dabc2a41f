"""``./sail paper``: reproduce the paper's Tables 1 and 2 and its film-shape claim.

Run as ``paper (console script of sail_tools; ./sail paper) [--json] [--set NAME=VALUE ...]
[--params FILE.yaml] [--figure [film|tables|all] [--output DIR]]``.

Without overrides the rows are computed at the paper's sector angles and shown beside
the paper's values with the relative deviation. With ``--set`` or ``--params`` the rows
are ours alone: at the paper's three sector angles while ``sector_angle_rad`` keeps its
default (pi), else in one row at the value given.

Every input ends: a sector narrower than :data:`MIN_SECTOR_ANGLE_RAD`, or parameters
whose turn would last more than :data:`MAX_PAPER_TURN_TIME_S`, are refused with one line
naming them (exit 2), as is any value the paper's equations cannot take.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from sail_core.params import ParameterError, SailParameters, parse_assignment
from sail_core.safe_yaml import YamlFileError
from sail_dynamics.core import film
from sail_dynamics.core.integrate import TurnNotReached
from sail_dynamics.core.momentum_triangle import momentum_triangle, tilt_for_sail_rate_rad
from sail_dynamics.core.turns import turn_with_flywheel, turn_without_flywheel

from . import figures
from .cli import ArgumentParser, CliError, fail, output_dir

MIN_SECTOR_ANGLE_RAD = 0.01
"""Narrowest sector the paper tools compute, rad. Eq (7)'s torque is proportional to
lambda, so a turn lasts as lambda^(-1/2): Table 1's 1 rad turn takes 12 000 s at 0.01
rad, a few seconds of RK4 at TURN_STEP_S; at 1e-300 rad it would take 1e153 s, and the
tools would never end."""

MAX_PAPER_TURN_TIME_S = 20000.0
"""Longest turn (or control phase, with the flywheel) the paper tools integrate, s:
fifteen times the paper's longest (Table 1, lambda = pi/4: 1355 s). Parameters that
give a longer one (a vanishing torque: little sunlight, a sun near the film's plane, a
sail of huge inertia) are refused instead of integrated for minutes."""

PAPER_TABLE1 = (
    # Paper, Table 1: lambda (rad), turn time (s), |change of omega_s| (rad/s), energy (J).
    {"sector_angle_rad": math.pi, "turn_time_s": 677.0,
     "spin_rate_change_rad_s": 1e-4, "energy_j": 4500e3},
    {"sector_angle_rad": math.pi / 2, "turn_time_s": 958.0,
     "spin_rate_change_rad_s": 1e-5, "energy_j": 3160e3},
    {"sector_angle_rad": math.pi / 4, "turn_time_s": 1355.0,
     "spin_rate_change_rad_s": 1e-6, "energy_j": 2235e3},
)
PAPER_TABLE2 = (
    # Paper, Table 2: lambda (rad), reflectivity-control time (s), total time (s), energy (J).
    {"sector_angle_rad": math.pi, "control_time_s": 100.0, "turn_time_s": 373.0,
     "energy_j": 663e3},
    {"sector_angle_rad": math.pi / 2, "control_time_s": 140.0, "turn_time_s": 400.0,
     "energy_j": 467e3},
    {"sector_angle_rad": math.pi / 4, "control_time_s": 200.0, "turn_time_s": 420.0,
     "energy_j": 339e3},
)
PAPER_FILM = {"edge_ratio_max": 2.0e-4}
"""Paper, text after eq (6): the film edge deflects by less than 0.02 % of R_f."""

_LAMBDA_NAMES = {math.pi: "pi", math.pi / 2: "pi/2", math.pi / 4: "pi/4"}
FIGURE_NAMES = ("film", "tables", "all")


def check_computable(params: SailParameters) -> None:
    """Raise :class:`ParameterError` for a sector narrower than
    :data:`MIN_SECTOR_ANGLE_RAD` (the turn scripts would not end)."""
    if params.sector_angle_rad < MIN_SECTOR_ANGLE_RAD:
        raise ParameterError("sector_angle_rad", params.sector_angle_rad,
                             f"at least MIN_SECTOR_ANGLE_RAD = {MIN_SECTOR_ANGLE_RAD} rad in "
                             "the paper tools (a narrower sector turns the sail too slowly "
                             "to compute)")


def table1_row(params: SailParameters) -> dict:
    """One Table 1 row (SI units) from :func:`turn_without_flywheel`."""
    check_computable(params)
    r = turn_without_flywheel(params, max_time_s=MAX_PAPER_TURN_TIME_S)
    return {"sector_angle_rad": params.sector_angle_rad, "turn_time_s": r.turn_time_s,
            "energy_j": r.energy_j, "spin_rate_change_rad_s": r.spin_rate_change_rad_s}


def table2_row(params: SailParameters) -> dict:
    """One Table 2 row (SI units) from :func:`turn_with_flywheel`."""
    check_computable(params)
    r = turn_with_flywheel(params, max_time_s=MAX_PAPER_TURN_TIME_S)
    return {"sector_angle_rad": params.sector_angle_rad, "control_time_s": r.control_time_s,
            "turn_time_s": r.turn_time_s, "energy_j": r.energy_j}


def film_summary(params: SailParameters) -> dict:
    """The film numbers: static shape, eqs (4)-(6), and the shape at the sail-rate
    limit, eqs (28)-(29) with the momentum angle phi_ of the final triangle."""
    static = film.static_shape(params)
    limit = momentum_triangle(tilt_for_sail_rate_rad(params.max_sail_rate_rad_s, params),
                              params)
    turning = film.turning_shape(params, limit.sail_rate_rad_s,
                                 math.sin(limit.spin_to_sail_rad))
    return {"edge_angle_rad": static.edge_angle_rad,
            "edge_deflection_m": static.edge_deflection_m,
            "edge_ratio": static.edge_ratio,
            "edge_angle_as_printed_eq4_rad": float(
                film.static_angle_as_printed_rad(params.film_radius_m, params)),
            "turning_sail_rate_rad_s": limit.sail_rate_rad_s,
            "turning_edge_angle_rad": turning.edge_angle_rad,
            "turning_edge_deflection_m": turning.edge_deflection_m,
            "turning_edge_ratio": turning.edge_ratio}


def _deviation(ours: dict, paper: dict, keys) -> dict:
    # The paper gives |change of omega_s|; compare magnitudes for that column.
    return {k: (abs(ours[k]) if k == "spin_rate_change_rad_s" else ours[k]) / paper[k] - 1.0
            for k in keys}


def build_report(params: SailParameters, with_paper: bool) -> dict:
    """The ``--json`` object: ``{"table1": [...], "table2": [...], "film": {...}}``."""
    if params.sector_angle_rad == SailParameters().sector_angle_rad:
        angles = [row["sector_angle_rad"] for row in PAPER_TABLE1]
    else:
        angles = [params.sector_angle_rad]
    report = {"table1": [], "table2": [], "film": film_summary(params)}
    for i, lam in enumerate(angles):
        p = params.replace(sector_angle_rad=lam)
        for key, row, paper in (("table1", table1_row(p), PAPER_TABLE1[i]),
                                ("table2", table2_row(p), PAPER_TABLE2[i])):
            if with_paper:
                keys = [k for k in paper if k != "sector_angle_rad"]
                row["paper"] = dict(paper)
                row["deviation"] = _deviation(row, paper, keys)
            report[key].append(row)
    if with_paper:
        report["film"]["paper"] = dict(PAPER_FILM)
    return report


def _lam(value: float) -> str:
    for ref, name in _LAMBDA_NAMES.items():
        if math.isclose(value, ref, rel_tol=1e-12):
            return name
    return f"{value:.6g}"


def _cell(row: dict, key: str, scale: float, fmt: str) -> str:
    ours = format(row[key] * scale, fmt)
    if "paper" not in row:
        return ours
    return (f"{format(row['paper'][key] * scale, fmt)} / {ours} / "
            f"{100.0 * row['deviation'][key]:+.1f}%")


def format_text(report: dict) -> str:
    """The human-readable tables; cells are 'paper / ours / deviation' when the paper
    values are present."""
    with_paper = bool(report["table1"]) and "paper" in report["table1"][0]
    head = "paper / ours / dev" if with_paper else "ours"
    lines = ["Table 1 - turn by turn_angle_rad without flywheel, eqs (7)-(21)",
             f"  lambda | turn time, s ({head}) | change of omega_s, rad/s ({head}; "
             f"paper gives the magnitude) | energy, kJ ({head})"]
    for r in report["table1"]:
        lines.append(f"  {_lam(r['sector_angle_rad']):6} | {_cell(r, 'turn_time_s', 1, '.1f')}"
                     f" | {_cell(r, 'spin_rate_change_rad_s', 1, '.3g')}"
                     f" | {_cell(r, 'energy_j', 1e-3, '.0f')}")
    lines += ["", "Table 2 - turn with the compensating flywheel, eqs (22)-(40), "
              "reconstructed procedure (docs/paper-reproduction.md)",
              f"  lambda | control time, s ({head}) | total time, s ({head}) | "
              f"energy, kJ ({head})"]
    for r in report["table2"]:
        lines.append(f"  {_lam(r['sector_angle_rad']):6} | {_cell(r, 'control_time_s', 1, '.1f')}"
                     f" | {_cell(r, 'turn_time_s', 1, '.1f')}"
                     f" | {_cell(r, 'energy_j', 1e-3, '.0f')}")
    f = report["film"]
    claim = f.get("paper", {}).get("edge_ratio_max")
    lines += ["", "Film shape under the reflectivity torque, eqs (4)-(6)",
              f"  edge angle phi(R_f), eq (6):            {f['edge_angle_rad']:.4g} rad",
              f"  edge deflection int sin(phi) dr:        {f['edge_deflection_m']:.4g} m",
              f"  edge deflection / R_f:                  {100 * f['edge_ratio']:.4g} %"
              + (f"  (paper: < {100 * claim:g} %: "
                 f"{'holds' if f['edge_ratio'] < claim else 'does NOT hold'})"
                 if claim is not None else ""),
              f"  edge angle with eq (4) as printed:      "
              f"{f['edge_angle_as_printed_eq4_rad']:.4g} (dimensionally inconsistent)",
              f"Film while turning at omega_sail = {f['turning_sail_rate_rad_s']:.4g} rad/s, "
              "eqs (28)-(29)",
              f"  edge angle delta, eq (29):              {f['turning_edge_angle_rad']:.4g} rad",
              f"  edge deflection / R_f:                  {100 * f['turning_edge_ratio']:.4g} %"
              f" ({f['turning_edge_deflection_m']:.3g} m)"]
    return "\n".join(lines)


def write_film_figure(params: SailParameters, output_dir: Path) -> Path:
    """A Fig. 2-like picture of the film under the reflectivity torque; returns its path.

    The profile z(r) of :func:`film.static_shape` is drawn on the film as
    ``z(r) sin(psi)`` (largest in the plane OYZ, as the paper states, and antisymmetric
    about the torque axis: our assumption for the azimuthal shape).
    """
    plt = figures.pyplot()
    import numpy as np

    shape = film.static_shape(params, points=121)
    psi = np.linspace(0.0, 2.0 * np.pi, 145)
    rr, pp = np.meshgrid(shape.radius_m, psi)
    zz = np.outer(np.sin(psi), shape.deflection_m) * 1e3
    fig = plt.figure(figsize=(11, 4.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_surface(rr * np.cos(pp), rr * np.sin(pp), zz, cmap="viridis", linewidth=0,
                    rstride=4, cstride=4)
    ax.set_xlabel("x, m")
    ax.set_ylabel("y, m")
    ax.set_zlabel("z, mm")
    ax.set_title("Film under the reflectivity torque (z exaggerated)")
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.plot(shape.radius_m, shape.deflection_m * 1e3, color="C0")
    ax2.set_ylabel("deflection z(r) = int sin(phi) dr, mm", color="C0")
    ax2.set_xlabel("radius r, m")
    ax2.grid(True, alpha=0.3)
    ax3 = ax2.twinx()
    ax3.plot(shape.radius_m, shape.angle_rad * 1e6, "--", color="C1")
    ax3.set_ylabel("film angle phi(r), eq (5), urad", color="C1")
    ax2.set_title(f"edge: {shape.edge_deflection_m * 1e3:.2f} mm = "
                  f"{100 * shape.edge_ratio:.4f} % of R_f")
    fig.tight_layout()
    return figures.save(fig, output_dir / "film_shape.png", dpi=120)


def write_tables_figure(report: dict, output_dir: Path) -> Path:
    """``paper_tables.png``: Tables 1 and 2 beside our numbers, as grouped bars of the
    turn time and the energy at each sector angle; returns its path."""
    plt = figures.pyplot()
    import numpy as np

    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    for row_axes, key, title in ((axes[0], "table1", "Table 1, without flywheel"),
                                 (axes[1], "table2", "Table 2, with flywheel")):
        rows = report[key]
        x = np.arange(len(rows))
        names = [_lam(r["sector_angle_rad"]) for r in rows]
        for ax, col, scale, unit in ((row_axes[0], "turn_time_s", 1.0, "turn time, s"),
                                     (row_axes[1], "energy_j", 1e-3, "energy, kJ")):
            ours = [r[col] * scale for r in rows]
            paper = [r["paper"][col] * scale if "paper" in r else np.nan for r in rows]
            ax.bar(x - 0.2, paper, 0.4, label="paper", color="0.6")
            bars = ax.bar(x + 0.2, ours, 0.4, label="ours", color="C0")
            for b, r in zip(bars, rows):
                if "deviation" in r:
                    ax.annotate(f"{100 * r['deviation'][col]:+.2f} %",
                                (b.get_x() + b.get_width() / 2, b.get_height()),
                                ha="center", va="bottom", fontsize=8)
            ax.set_xticks(x, [f"lambda = {n}" for n in names])
            ax.set_ylabel(unit)
            ax.set_title(f"{title}: {unit.split(',')[0]}")
            ax.grid(True, axis="y", alpha=0.3)
            ax.legend(fontsize=8, loc="lower right")
    fig.suptitle("The paper's tables beside ours (deviation = ours / paper - 1)")
    fig.tight_layout()
    return figures.save(fig, output_dir / "paper_tables.png")


def computed(prog: str, compute, given: "list[str]"):
    """``compute()``, or exit 2 with one line when the paper's equations cannot take the
    parameters ``given`` (``NAME=VALUE`` texts, or the file they came from)."""
    values = ", ".join(given) or "the paper's values"
    try:
        return compute()
    except ParameterError as exc:
        fail(prog, exc)
    except TurnNotReached:
        fail(prog, f"with {values}: the turn would last more than MAX_PAPER_TURN_TIME_S = "
             f"{MAX_PAPER_TURN_TIME_S} s (the torque of eq (7) is too small); these tools "
             "compute none so long")
    except (ArithmeticError, ValueError) as exc:
        fail(prog, f"with {values}: the paper's equations cannot be evaluated ({exc})")


def _parser() -> argparse.ArgumentParser:
    ap = ArgumentParser(prog="sail paper", description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="override a parameter (repeatable; pi expressions allowed)")
    ap.add_argument("--params", type=Path, metavar="FILE.yaml",
                    help="load parameters from a YAML file (before --set)")
    ap.add_argument("--figure", choices=FIGURE_NAMES, nargs="?", const="all",
                    help="write a figure: film (Fig. 2, film_shape.png), tables (Tables 1 and "
                    "2 beside ours, paper_tables.png), all (both; the default)")
    ap.add_argument("--output", type=Path, default=Path("."), metavar="DIR",
                    help="directory for --figure (default: current directory)")
    return ap


def main(argv=None) -> int:
    """Entry point; returns the exit status (0 ok, 2 bad parameters)."""
    args = _parser().parse_args(argv)
    prog = "sail paper"
    try:
        params = SailParameters.from_yaml(args.params) if args.params else SailParameters()
        params = params.from_mapping(dict(parse_assignment(s) for s in args.set), base=params)
        if args.figure:
            output_dir(args.output)
    except (ParameterError, YamlFileError, CliError) as exc:
        fail(prog, exc)
    given = ([f"--params {args.params}"] if args.params else []) + list(args.set)
    with_paper = not args.set and args.params is None
    report = computed(prog, lambda: build_report(params, with_paper), given)
    if args.figure:
        if args.figure in ("film", "all"):
            print(f"wrote {computed(prog, lambda: write_film_figure(params, args.output), given)}")
        if args.figure in ("tables", "all"):
            print(f"wrote {write_tables_figure(report, args.output)}")
        return 0
    print(json.dumps(report, indent=2) if args.json else format_text(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
