"""``./sail trade``: the time-energy trade-off over the sector angle, both configurations.

Run as ``trade (console script of sail_tools; ./sail trade) [--points N] [--front]
[--front-turn-rad R] [--json] [--output DIR] [--set NAME=VALUE ...]``.

For sector angles lambda = k pi / N (k = 1..N; N = 16 by default, so pi/4, pi/2 and pi
are on the grid) it computes, with the ROS-free paper core, the turn time and the
switching energy of the 1 rad turn without the flywheel (eqs 7-21, Table 1) and with it
(eqs 22-40, the reconstructed Table 2 procedure), and draws ``trade.png``: energy
against time for each configuration, the paper's Table 1 and 2 points marked, and both
against lambda. The paper's model makes the torque proportional to lambda (eq 7), so
the grid stops at pi, the largest sector the paper uses; beyond it a real sector's
torque grows less than linearly (it is zero for a full circle).

``--front`` adds the Pareto front of turns that arrive and stop
(:func:`sail_dynamics.core.optimal.front`, shot on the plant models themselves): for
the paper's model without flywheel and the 3-D sail with it, a turn of
``--front-turn-rad`` (1 rad, the demo's) about OM, at sector angles pi/4, pi/2 and pi,
each the minimum-time (bang-bang) turn and bang-coast-bang turns accelerating for
:data:`FRONT_COAST_FRACTIONS` of its switch time; ``front.png`` draws energy against
time with the points no other beats in both. It takes minutes (each point is a
shooting on the model).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from sail_core.params import ParameterError, SailParameters, parse_assignment

from . import figures
from .cli import ArgumentParser, CliError, fail, output_dir
from .paper_cli import PAPER_TABLE1, PAPER_TABLE2, computed, table1_row, table2_row

FRONT_SECTORS_RAD = (math.pi / 4, math.pi / 2, math.pi)
FRONT_COAST_FRACTIONS = (0.25, 0.5, 0.75)
FRONT_CASES = (("paper", False), ("multibody", True))
"""(model, flywheel) of the front: the paper's Table 1 model and the demo's sail. Not
the paper's model with the flywheel, whose reference has no bracket (docs/control.md)."""
MAX_FRONT_TURN_RAD = 1.5
"""Largest ``--front-turn-rad``: issue 14's range of turns (0.1-1.5 rad)."""

MAX_POINTS = 64
"""Most sector angles of the grid: pi/64 is then the narrowest, and the 64 rows take
half a minute; a larger --points would only take longer."""


def trade_rows(params: SailParameters, points: int = 16) -> list:
    """One row per lambda = k pi / points: ``sector_angle_rad``, and for ``without`` and
    ``with`` the flywheel ``turn_time_s`` and ``energy_j`` (SI)."""
    rows = []
    for k in range(1, points + 1):
        p = params.replace(sector_angle_rad=math.pi * k / points)
        t1, t2 = table1_row(p), table2_row(p)
        rows.append({"sector_angle_rad": p.sector_angle_rad,
                     "without_flywheel": {"turn_time_s": t1["turn_time_s"],
                                          "energy_j": t1["energy_j"]},
                     "with_flywheel": {"turn_time_s": t2["turn_time_s"],
                                       "energy_j": t2["energy_j"],
                                       "control_time_s": t2["control_time_s"]}})
    return rows


def write_trade_figure(rows: list, output_dir: Path, with_paper: bool = True) -> Path:
    """``trade.png`` in ``output_dir``; returns its path."""
    plt = figures.pyplot()
    import numpy as np

    lam = np.array([r["sector_angle_rad"] for r in rows])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5))
    for key, label, color, paper in (("without_flywheel", "without flywheel (Table 1)", "C0",
                                      PAPER_TABLE1),
                                     ("with_flywheel", "with flywheel (Table 2)", "C1",
                                      PAPER_TABLE2)):
        t = np.array([r[key]["turn_time_s"] for r in rows])
        e = np.array([r[key]["energy_j"] for r in rows]) / 1e3
        ax.plot(t, e, "o-", ms=3, color=color, label=f"ours, {label}")
        for lam_ref, name in ((math.pi, "pi"), (math.pi / 2, "pi/2"), (math.pi / 4, "pi/4")):
            i = int(np.argmin(abs(lam - lam_ref)))
            if math.isclose(lam[i], lam_ref, rel_tol=1e-9):
                ax.annotate(f"lambda={name}", (t[i], e[i]), textcoords="offset points",
                            xytext=(6, 4), fontsize=8, color=color)
        if with_paper:
            ax.plot([p["turn_time_s"] for p in paper], [p["energy_j"] / 1e3 for p in paper],
                    "x" if key == "without_flywheel" else "+", color="k", ms=10, mew=2,
                    label=f"paper, {label}")
        bx.plot(lam / math.pi, t, "-", color=color, label=f"turn time, {label}")
        bx.plot([], [], "--", color=color, label=f"energy, {label}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("turn time, s (log)")
    ax.set_ylabel("switching energy, kJ (eq 21; log)")
    ax.set_title("time-energy trade-off over the sector angle lambda (1 rad turn)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    bx2 = bx.twinx()
    for key, color in (("without_flywheel", "C0"), ("with_flywheel", "C1")):
        bx2.plot(lam / math.pi, [r[key]["energy_j"] / 1e3 for r in rows], "--", color=color)
    bx.set_xlabel("sector angle lambda / pi")
    bx.set_ylabel("turn time, s (solid)")
    bx2.set_ylabel("switching energy, kJ (dashed)")
    bx.set_title("both against lambda")
    bx.grid(True, alpha=0.3)
    bx.legend(fontsize=8, loc="upper center")
    fig.tight_layout()
    return figures.save(fig, output_dir / "trade.png")


def front_rows(params: SailParameters, turn_rad: float = 1.0,
               sectors_rad=FRONT_SECTORS_RAD, coast_fractions=FRONT_COAST_FRACTIONS,
               cases=FRONT_CASES) -> list:
    """One row per reference turn of :func:`~sail_dynamics.core.optimal.front`, for each
    (model, flywheel) of ``cases``: ``model``, ``with_flywheel``, ``sector_angle_rad``,
    ``accelerate_s``, ``coast_s``, ``brake_s``, ``time_s``, ``energy_j`` (SI) and
    ``pareto`` (no other turn of the same case is as fast and as cheap)."""
    from sail_dynamics.core import optimal
    from sail_dynamics.core.models import make_plant

    from .control_table import turn_target_axis

    rows = []
    for model, with_flywheel in cases:
        plant = make_plant(model, params, with_flywheel)
        for turn, pareto in optimal.front(plant, turn_target_axis(plant, turn_rad),
                                          sectors_rad, coast_fractions):
            rows.append({"model": model, "with_flywheel": with_flywheel,
                         "turn_rad": turn_rad, "sector_angle_rad": turn.sector_angle_rad,
                         "accelerate_s": turn.accelerate_s, "coast_s": turn.coast_s,
                         "brake_s": turn.brake_s, "time_s": turn.time_s,
                         "energy_j": turn.energy_j, "pareto": pareto})
    return rows


def write_front_figure(rows: list, output_dir: Path) -> Path:
    """``front.png`` in ``output_dir``: energy against time of :func:`front_rows`, one
    colour per case, the Pareto points filled; returns its path."""
    plt = figures.pyplot()
    fig, ax = plt.subplots(figsize=(8, 5.5))
    cases = list(dict.fromkeys((r["model"], r["with_flywheel"]) for r in rows))
    for i, case in enumerate(cases):
        mine = sorted((r for r in rows if (r["model"], r["with_flywheel"]) == case),
                      key=lambda r: r["time_s"])
        label = f"{case[0]} model, {'with' if case[1] else 'without'} flywheel"
        best = [r for r in mine if r["pareto"]]
        ax.plot([r["time_s"] for r in best], [r["energy_j"] / 1e6 for r in best], "o-",
                color=f"C{i}", label=f"{label}: front")
        others = [r for r in mine if not r["pareto"]]
        ax.plot([r["time_s"] for r in others], [r["energy_j"] / 1e6 for r in others], "o",
                mfc="none", color=f"C{i}", label=f"{label}: beaten")
        for r in mine:
            if r["coast_s"] == 0.0:
                ax.annotate(f"min. time, lambda={r['sector_angle_rad'] / math.pi:.2f} pi",
                            (r["time_s"], r["energy_j"] / 1e6), textcoords="offset points",
                            xytext=(6, 4), fontsize=7, color=f"C{i}")
    turn = rows[0]["turn_rad"] if rows else float("nan")
    ax.set_xlabel("turn time, rest to rest, s")
    ax.set_ylabel("switching energy, MJ (eq 21)")
    ax.set_title(f"time-energy front of a {turn:g} rad turn that stops (bang-bang and "
                 "bang-coast-bang)", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return figures.save(fig, output_dir / "front.png")


def format_text(rows: list) -> str:
    lines = ["lambda/pi | without flywheel: time, s | energy, kJ | with flywheel: time, s | "
             "energy, kJ"]
    for r in rows:
        a, b = r["without_flywheel"], r["with_flywheel"]
        lines.append(f"  {r['sector_angle_rad'] / math.pi:7.4f} | {a['turn_time_s']:24.1f} | "
                     f"{a['energy_j'] / 1e3:10.0f} | {b['turn_time_s']:21.1f} | "
                     f"{b['energy_j'] / 1e3:10.0f}")
    return "\n".join(lines)


def format_front(rows: list) -> str:
    lines = ["front: model, flywheel | lambda/pi | accelerate, coast, brake, s | time, s | "
             "energy, MJ | on the front"]
    for r in rows:
        lines.append(f"  {r['model']:9s} {'with' if r['with_flywheel'] else 'without':7s} | "
                     f"{r['sector_angle_rad'] / math.pi:5.3f} | {r['accelerate_s']:7.0f} "
                     f"{r['coast_s']:7.0f} {r['brake_s']:7.0f} | {r['time_s']:7.0f} | "
                     f"{r['energy_j'] / 1e6:8.3f} | {'yes' if r['pareto'] else 'no'}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = ArgumentParser(prog="sail trade", description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=16, help="sector angles k pi / N, "
                    f"k = 1..N (1 <= N <= {MAX_POINTS}; default 16)")
    ap.add_argument("--front", action="store_true", help="also the Pareto front of turns "
                    "that stop, on the paper's and the 3-D model (front.png; minutes)")
    ap.add_argument("--front-turn-rad", type=float, default=1.0, metavar="R",
                    help=f"the front's turn about OM, rad (default 1; at most "
                    f"{MAX_FRONT_TURN_RAD})")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--output", type=Path, default=Path("."), metavar="DIR",
                    help="folder for trade.png (default: the current folder)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="override a sail parameter (repeatable); the paper's points are "
                    "then not drawn")
    args = ap.parse_args(argv)
    if not 1 <= args.points <= MAX_POINTS:
        ap.error(f"--points = {args.points}: must be in [1, {MAX_POINTS}]")
    if not 0.0 < args.front_turn_rad <= MAX_FRONT_TURN_RAD:
        ap.error(f"--front-turn-rad = {args.front_turn_rad!r}: must be in (0, "
                 f"{MAX_FRONT_TURN_RAD}] rad")
    try:
        params = SailParameters.from_mapping(dict(parse_assignment(s) for s in args.set))
        output_dir(args.output)
    except (ParameterError, CliError) as exc:
        fail(ap.prog, exc)
    rows = computed(ap.prog, lambda: trade_rows(params, args.points), list(args.set))
    path = write_trade_figure(rows, args.output, with_paper=not args.set)
    out = {"rows": rows, "figure": str(path)}
    if args.front:
        front = computed(ap.prog, lambda: front_rows(params, args.front_turn_rad),
                         list(args.set))
        out.update(front=front, front_figure=str(write_front_figure(front, args.output)))
    if args.json:
        print(json.dumps(out))
        return 0
    print(format_text(rows))
    if args.front:
        print(format_front(out["front"]))
    print("wrote " + " and ".join(str(out[k]) for k in ("figure", "front_figure") if k in out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
