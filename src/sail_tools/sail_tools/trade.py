"""``./sail trade``: the time-energy trade-off over the sector angle, both configurations.

Run as ``trade (console script of sail_tools; ./sail trade) [--points N] [--json] [--output DIR]
[--set NAME=VALUE ...]``.

For sector angles lambda = k pi / N (k = 1..N; N = 16 by default, so pi/4, pi/2 and pi
are on the grid) it computes, with the ROS-free paper core, the turn time and the
switching energy of the 1 rad turn without the flywheel (eqs 7-21, Table 1) and with it
(eqs 22-40, the reconstructed Table 2 procedure), and draws ``trade.png``: energy
against time for each configuration, the paper's Table 1 and 2 points marked, and both
against lambda. The paper's model makes the torque proportional to lambda (eq 7), so
the grid stops at pi, the largest sector the paper uses; beyond it a real sector's
torque grows less than linearly (it is zero for a full circle).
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


def format_text(rows: list) -> str:
    lines = ["lambda/pi | without flywheel: time, s | energy, kJ | with flywheel: time, s | "
             "energy, kJ"]
    for r in rows:
        a, b = r["without_flywheel"], r["with_flywheel"]
        lines.append(f"  {r['sector_angle_rad'] / math.pi:7.4f} | {a['turn_time_s']:24.1f} | "
                     f"{a['energy_j'] / 1e3:10.0f} | {b['turn_time_s']:21.1f} | "
                     f"{b['energy_j'] / 1e3:10.0f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = ArgumentParser(prog="sail trade", description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=16, help="sector angles k pi / N, "
                    f"k = 1..N (1 <= N <= {MAX_POINTS}; default 16)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--output", type=Path, default=Path("."), metavar="DIR",
                    help="folder for trade.png (default: the current folder)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="override a sail parameter (repeatable); the paper's points are "
                    "then not drawn")
    args = ap.parse_args(argv)
    if not 1 <= args.points <= MAX_POINTS:
        ap.error(f"--points = {args.points}: must be in [1, {MAX_POINTS}]")
    try:
        params = SailParameters.from_mapping(dict(parse_assignment(s) for s in args.set))
        output_dir(args.output)
    except (ParameterError, CliError) as exc:
        fail(ap.prog, exc)
    rows = computed(ap.prog, lambda: trade_rows(params, args.points), list(args.set))
    path = write_trade_figure(rows, args.output, with_paper=not args.set)
    if args.json:
        print(json.dumps({"rows": rows, "figure": str(path)}))
    else:
        print(format_text(rows))
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
