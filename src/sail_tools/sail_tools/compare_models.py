"""Paper model vs 3-D multibody model on the paper's Table 1 and Table 2 turns.

Run as ``compare_models (console script of sail_tools) [--json] [--figure PATH]
[--max-time S]``. It prints both models' turn times and energies side by side (the
numbers of docs/model-comparison.md) and draws the figure of that page.

How the multibody turns are driven (see docs/model-comparison.md):

- Without flywheel: the paper's open-loop pattern (sector lambda at N2 in film at N1)
  is held fixed in the despun frame N at the azimuth whose torque points along the
  paper's turn axis OM (azimuth alpha in N), until z_B has turned by turn_angle_rad
  or ``--max-time`` has passed.
- With the flywheel (momentum ratio 1), two drives: "paper schedule" replays the
  paper model's control phase (sector towards +OM until its switch time, towards -OM
  until its control time, then uniform) for the paper model's turn time and more;
  "hold + coast" holds the +OM sector for the paper model's control time and then
  coasts with the film uniform, until z_B has turned by turn_angle_rad.

Energy is w_s times the switched (quantised) panel area, summed over the time the
pattern is held.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from sail_core import attitude, optics
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern, sector_center_for_torque_azimuth
from sail_core.units import SPEED_OF_LIGHT_M_S
from sail_dynamics.core.multibody import MultibodyModel
from sail_dynamics.core.paper_equations import initial_attitude, turn_axis
from sail_dynamics.core.turns import turn_with_flywheel, turn_without_flywheel

from . import figures

SECTOR_ANGLES_RAD = (math.pi, math.pi / 2, math.pi / 4)
CHUNK_S = 50.0            # observation interval of the multibody runs, s
DEFAULT_MAX_TIME_S = 3.0e6
LABELS = {math.pi: "pi", math.pi / 2: "pi/2", math.pi / 4: "pi/4"}


def _om_pattern(params: SailParameters, sign: float = 1.0) -> ReflectivityPattern:
    """The paper's sector with its torque along +OM (sign 1) or -OM (-1), OM at azimuth
    alpha in N (eq. 9: N starts as F1, x_N = x_I)."""
    azimuth = params.turn_axis_angle_rad + (0.0 if sign > 0 else math.pi)
    return ReflectivityPattern(sector_center_for_torque_azimuth(azimuth),
                               params.sector_angle_rad, params.reflectivity_low,
                               params.reflectivity_high)


def _run(plant: MultibodyModel, schedule, max_time_s: float, target_rad: "float | None",
         switch_times_s=()):
    """Step in chunks; ``schedule(t) -> pattern``, constant between ``switch_times_s``
    (chunks end there). Stops at ``target_rad`` (linear interpolation inside the last
    chunk) or at ``max_time_s``. Returns a dict with the history and the arrival time
    (None if not reached)."""
    state = plant.initial_state()
    t, energy = 0.0, 0.0
    times, angles = [0.0], [0.0]
    arrival = None
    while t < max_time_s - 1e-9:
        pattern = schedule(t)
        dt = min([CHUNK_S, max_time_s - t] + [b - t for b in switch_times_s if b > t + 1e-9])
        state, area_m2 = plant.step(state, pattern, dt)
        energy += optics.switching_power_w(plant.params.switching_power_w_m2, area_m2) * dt
        t += dt
        angle = float(plant.turned_angle_rad(state))
        times.append(t)
        angles.append(angle)
        if target_rad is not None and angle >= target_rad:
            arrival = times[-2] + (target_rad - angles[-2]) / (angle - angles[-2]) * dt
            break
    return {"state": state, "time_s": np.array(times), "turned_angle_rad": np.array(angles),
            "arrival_s": arrival, "energy_j": energy, "end_s": t}


def _turn_axis_error_rad(plant: MultibodyModel, state, params: SailParameters) -> float:
    """Angle between the axis the sail actually turned about (z0 x z) and OM in I."""
    z0 = plant.spin_axis_inertial(plant.initial_state())
    axis = np.cross(z0, plant.spin_axis_inertial(state))
    om = initial_attitude(params) @ np.array(turn_axis(params))     # eq (9) in I, via F1
    return attitude.angle_between(axis, om)


def table1(base: SailParameters, max_time_s: float) -> list:
    """Rows of the no-flywheel comparison."""
    rows = []
    for lam in SECTOR_ANGLES_RAD:
        params = base.replace(sector_angle_rad=lam)
        paper = turn_without_flywheel(params)
        plant = MultibodyModel(params)
        pattern = _om_pattern(params)
        run = _run(plant, lambda t: pattern, max_time_s, params.turn_angle_rad)
        hist_t, hist_a = run["time_s"], run["turned_angle_rad"]
        at_paper_time = float(np.interp(paper.turn_time_s, hist_t, hist_a))
        early = hist_t <= 1.0e4
        rate = float(np.polyfit(hist_t[early], hist_a[early], 1)[0])
        rows.append({
            "sector": LABELS[lam], "sector_angle_rad": lam,
            "paper_turn_time_s": paper.turn_time_s, "paper_energy_j": paper.energy_j,
            "paper_spin_rate_change_rad_s": paper.spin_rate_change_rad_s,
            "multibody_turn_time_s": run["arrival_s"],
            "multibody_end_time_s": run["end_s"],
            "multibody_final_angle_rad": float(hist_a[-1]),
            "multibody_energy_j": run["energy_j"],
            "multibody_angle_at_paper_time_rad": at_paper_time,
            "multibody_precession_rate_rad_s": rate,
            "precession_rate_m_over_h_rad_s": _m_over_h(plant, params),
            "multibody_spin_rate_change_rad_s": float(run["state"].spin_rate_rad_s)
            - params.spin_rate_rad_s,
            "turn_axis_from_om_rad": _turn_axis_error_rad(plant, run["state"], params),
            "history": (hist_t, hist_a, paper.time_s, paper.turned_angle_rad),
        })
    return rows


def _m_over_h(plant: MultibodyModel, params: SailParameters) -> float:
    """Gyroscope estimate M / H at the start: the physical sector moment (srp.py)
    over the hub + film spin momentum, rad/s."""
    geometry = plant.geometry
    count = round(params.sector_angle_rad / geometry.panel_width_rad)
    moment = ((params.reflectivity_high - params.reflectivity_low)
              * params.solar_flux_w_m2 / SPEED_OF_LIGHT_M_S
              * math.cos(params.initial_sun_angle_rad) ** 2 * geometry.radial_moment_m3
              * 2.0 * math.sin(0.5 * count * geometry.panel_width_rad))
    return moment / (params.inertia_spin_kg_m2 * params.spin_rate_rad_s)


def table2(base: SailParameters, max_time_s: float) -> list:
    """Rows of the with-flywheel comparison."""
    rows = []
    for lam in SECTOR_ANGLES_RAD:
        params = base.replace(sector_angle_rad=lam, flywheel_momentum_ratio=1.0)
        paper = turn_with_flywheel(params)
        plant = MultibodyModel(params, with_flywheel=True)
        up, down = _om_pattern(params, 1.0), _om_pattern(params, -1.0)
        uniform = ReflectivityPattern.uniform(params.reflectivity_high)

        def paper_schedule(t):
            if t < paper.switch_time_s - 1e-6:
                return up
            return down if t < paper.control_time_s - 1e-6 else uniform

        def hold_coast(t):
            return up if t < paper.control_time_s - 1e-6 else uniform

        switches = (paper.switch_time_s, paper.control_time_s)
        replay = _run(plant, paper_schedule, 10.0 * paper.turn_time_s, None, switches)
        coast = _run(plant, hold_coast, max_time_s, params.turn_angle_rad, switches[1:])
        rows.append({
            "sector": LABELS[lam], "sector_angle_rad": lam,
            "paper_control_time_s": paper.control_time_s,
            "paper_switch_time_s": paper.switch_time_s,
            "paper_turn_time_s": paper.turn_time_s, "paper_energy_j": paper.energy_j,
            "replay_end_time_s": replay["end_s"],
            "replay_final_angle_rad": float(replay["turned_angle_rad"][-1]),
            "replay_energy_j": replay["energy_j"],
            "coast_turn_time_s": coast["arrival_s"],
            "coast_energy_j": coast["energy_j"],
            "coast_rate_rad_s": float(np.linalg.norm(coast["state"].omega_despun_xy_rad_s)),
            "history": (coast["time_s"], coast["turned_angle_rad"], paper.time_s,
                        paper.rotation_angle_rad, replay["time_s"], replay["turned_angle_rad"]),
        })
    return rows


def _fmt(v, spec=".4g"):
    return "not reached" if v is None else format(v, spec)


def markdown(rows1: list, rows2: list) -> str:
    """Both tables as Markdown."""
    out = ["Table 1 (no flywheel; the sector held along OM in N)", "",
           "| lambda | paper time, s | paper energy, kJ | 3-D time to 1 rad, s | "
           "3-D energy, kJ | 3-D angle at paper time, rad | 3-D rate, rad/s | M/H, rad/s | "
           "turn axis from OM, rad | paper d omega_s | 3-D d omega_s |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows1:
        out.append(
            f"| {r['sector']} | {r['paper_turn_time_s']:.1f} | {r['paper_energy_j'] / 1e3:.0f} | "
            f"{_fmt(r['multibody_turn_time_s'], '.4g')} | {r['multibody_energy_j'] / 1e3:.4g} | "
            f"{r['multibody_angle_at_paper_time_rad']:.3e} | "
            f"{r['multibody_precession_rate_rad_s']:.4e} | "
            f"{r['precession_rate_m_over_h_rad_s']:.4e} | "
            f"{r['turn_axis_from_om_rad']:.3f} | {r['paper_spin_rate_change_rad_s']:.2e} | "
            f"{r['multibody_spin_rate_change_rad_s']:.2e} |")
    out += ["", "Table 2 (flywheel cancelling the hub + film momentum)", "",
            "| lambda | paper control, s | paper turn, s | paper energy, kJ | "
            "3-D replay: angle at 10x paper time, rad | 3-D replay energy, kJ | "
            "3-D hold+coast: time to 1 rad, s | 3-D hold+coast energy, kJ | coast rate, rad/s |",
            "|---|---|---|---|---|---|---|---|---|"]
    for r in rows2:
        out.append(
            f"| {r['sector']} | {r['paper_control_time_s']:.1f} | {r['paper_turn_time_s']:.1f} | "
            f"{r['paper_energy_j'] / 1e3:.0f} | {r['replay_final_angle_rad']:.3e} | "
            f"{r['replay_energy_j'] / 1e3:.4g} | {_fmt(r['coast_turn_time_s'], '.5g')} | "
            f"{r['coast_energy_j'] / 1e3:.4g} | {r['coast_rate_rad_s']:.3e} |")
    return "\n".join(out)


def figure(rows1: list, rows2: list, path: Path) -> None:
    """Turn angle against time, both models, both configurations."""
    plt = figures.pyplot()

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8))
    for r in rows1:
        t, a, tp, ap = r["history"]
        line, = ax1.loglog(t[1:], a[1:], label=f"3-D, lambda = {r['sector']}")
        ax1.loglog(tp[1:], ap[1:], "--", color=line.get_color(),
                   label=f"paper eq. (7), lambda = {r['sector']}")
    ax1.axhline(1.0, color="k", lw=0.5)
    ax1.set(title="Without flywheel", xlabel="time, s", ylabel="turn angle of z_B, rad")
    ax1.legend(fontsize=7)
    for r in rows2:
        t, a, tp, ap, tr, ar = r["history"]
        line, = ax2.loglog(t[1:], a[1:], label=f"3-D hold+coast, lambda = {r['sector']}")
        ax2.loglog(tp[1:], ap[1:], "--", color=line.get_color(),
                   label=f"paper model, lambda = {r['sector']}")
        ax2.loglog(tr[1:], ar[1:], ":", color=line.get_color(),
                   label=f"3-D paper schedule, lambda = {r['sector']}")
    ax2.axhline(1.0, color="k", lw=0.5)
    ax2.set(title="With flywheel (zero total momentum)", xlabel="time, s",
            ylabel="turn angle of z_B, rad")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    figures.save(fig, path)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    parser.add_argument("--figure", type=Path, help="write the figure (PNG) here")
    parser.add_argument("--max-time", type=float, default=DEFAULT_MAX_TIME_S,
                        help="longest simulated turn, s (default %(default)g)")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.max_time) and args.max_time > 0):
        parser.error(f"--max-time = {args.max_time!r}: must be a finite number > 0 s")
    base = SailParameters()
    rows1, rows2 = table1(base, args.max_time), table2(base, args.max_time)
    if args.figure is not None:
        figure(rows1, rows2, args.figure)
    if args.json:
        strip = [{k: v for k, v in r.items() if k != "history"} for r in rows1 + rows2]
        print(json.dumps(strip, indent=2))
    else:
        print(markdown(rows1, rows2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
