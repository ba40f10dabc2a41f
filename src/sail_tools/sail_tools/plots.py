"""The run's figures, drawn from its MCAP recording (matplotlib, Agg backend, PNG).

:func:`make_plots` reads the recording with :mod:`.recording` (mcap-ros2-support, the
schemas in the file) and writes into a folder:

- ``angles.png``: sun angle and turn angle against simulated time (``/sail_state``)
- ``spin_rate.png``: spin rate, transverse rate of the spin axis, flywheel rate
- ``power_energy.png``: power and cumulative energy of the turn (``/energy``)
- ``momentum.png``: the momentum vectors in I, their magnitudes, and the angles of the
  momentum triangle (hub + film, flywheel, total)
- ``film.png``: the film's deflection profile at several instants, and its edge
  deflection against time (``/film_shape``)
- ``commands.png``: the sector the plant held (``/reflectivity_applied``)

Any recording of our graph works: ``./sail replay FILE --plots DIR`` draws them too.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import figures
from .recording import read_messages, stamp_s

TOPICS = ("/sail_state", "/energy", "/film_shape", "/reflectivity_applied")
FIGURES = ("angles", "spin_rate", "power_energy", "momentum", "film", "commands")


def _vec(v) -> list:
    return [v.x, v.y, v.z]


def load_series(recording: "str | Path") -> dict:
    """Arrays per topic from the recording, sorted by stamp, one row per distinct stamp
    (a lockstep plant re-publishes its initial state until the first command)."""
    raw = {t: {} for t in TOPICS}
    for topic, _t, m in read_messages(recording, list(TOPICS)):
        raw[topic][stamp_s(m.header.stamp)] = m
    out = {}
    s = [raw["/sail_state"][k] for k in sorted(raw["/sail_state"])]
    if s:
        out["state"] = {
            "t_s": np.array(sorted(raw["/sail_state"])),
            "sun_angle_rad": np.array([m.sun_angle_rad for m in s]),
            "turned_angle_rad": np.array([m.turned_angle_rad for m in s]),
            "spin_rate_rad_s": np.array([m.spin_rate_rad_s for m in s]),
            "flywheel_rate_rad_s": np.array([m.flywheel_rate_rad_s for m in s]),
            "omega_despun_rad_s": np.array([_vec(m.omega_despun_rad_s) for m in s]),
            "momentum_hub_film_n_m_s": np.array([_vec(m.momentum_hub_film_n_m_s) for m in s]),
            "momentum_flywheel_n_m_s": np.array([_vec(m.momentum_flywheel_n_m_s) for m in s]),
            "momentum_total_n_m_s": np.array([_vec(m.momentum_total_n_m_s) for m in s]),
            "has_flywheel": bool(s[0].has_flywheel), "model": s[0].model}
    e = [raw["/energy"][k] for k in sorted(raw["/energy"])]
    if e:
        out["energy"] = {"t_s": np.array(sorted(raw["/energy"])),
                         "power_w": np.array([m.power_w for m in e]),
                         "turn_energy_j": np.array([m.turn_energy_j for m in e]),
                         "energy_j": np.array([m.energy_j for m in e])}
    f = [raw["/film_shape"][k] for k in sorted(raw["/film_shape"])]
    if f:
        out["film"] = {"t_s": np.array(sorted(raw["/film_shape"])),
                       "radius_m": [np.asarray(m.radius_m) for m in f],
                       "deflection_m": [np.asarray(m.deflection_m) for m in f],
                       "edge_deflection_m": np.array([m.edge_deflection_m for m in f]),
                       "cause": np.array([m.cause for m in f])}
    a = [raw["/reflectivity_applied"][k] for k in sorted(raw["/reflectivity_applied"])]
    if a:
        out["applied"] = {"t_s": np.array(sorted(raw["/reflectivity_applied"])),
                          "width_rad": np.array([m.width_rad for m in a]),
                          "center_azimuth_rad": np.array([m.center_azimuth_rad for m in a]),
                          "switched_area_m2": np.array([m.switched_area_m2 for m in a])}
    return out


def _angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between rows of a and b, deg; nan where either is zero."""
    na, nb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.einsum("ij,ij->i", a, b) / (na * nb)
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def window_mean(t_s: np.ndarray, cumulative: np.ndarray, windows: int = 100):
    """Mean rate of a cumulative quantity over ~len/windows samples: (centres, rates).
    A law that pulses the sector period by period draws a solid block as a step
    plot; its mean power (its duty cycle times the full power) is what reads."""
    n = max(1, len(t_s) // windows)
    idx = np.arange(0, len(t_s), n)
    if idx[-1] != len(t_s) - 1:
        idx = np.append(idx, len(t_s) - 1)
    dt = np.diff(t_s[idx])
    keep = dt > 0
    rates = np.diff(cumulative[idx])[keep] / dt[keep]
    centres = (0.5 * (t_s[idx][1:] + t_s[idx][:-1]))[keep]
    return centres, rates


def make_plots(recording: "str | Path", out_dir: "str | Path", title: str = "",
               end_s: "float | None" = None) -> list:
    """Write the PNGs of :data:`FIGURES` that the recording has data for; return their
    paths. ``end_s``: the turn's end (simulated s), marked on the time axes."""
    plt = figures.pyplot()

    data = load_series(recording)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    prefix = f"{title}: " if title else ""

    def finish(fig, axes, name, time_axes=None):
        axes = list(np.atleast_1d(axes).ravel())
        for ax in axes if time_axes is None else time_axes:
            if end_s is not None:
                ax.axvline(end_s, color="0.5", ls=":", lw=1, label="_turn end")
        for ax in axes:
            ax.grid(True, alpha=0.3)
        fig.tight_layout()
        written.append(figures.save(fig, out_dir / f"{name}.png"))

    st = data.get("state")
    if st is not None:
        t = st["t_s"]
        fig, ax = plt.subplots(figsize=(8, 4))
        ax.plot(t, st["turned_angle_rad"], label="turned angle (spin axis from its start)")
        ax.plot(t, st["sun_angle_rad"], label="sun angle (sun line to z_B)")
        ax.set_xlabel("simulated time, s")
        ax.set_ylabel("angle, rad")
        ax.set_title(prefix + "sun angle and turn angle")
        ax.legend()
        finish(fig, ax, "angles")

        fig, axes = plt.subplots(2 + st["has_flywheel"], 1, figsize=(8, 6.5), sharex=True)
        axes[0].plot(t, st["spin_rate_rad_s"])
        axes[0].set_ylabel("spin rate, rad/s")
        axes[0].set_title(prefix + "spin and turn rates")
        axes[0].ticklabel_format(axis="y", useOffset=False)
        axes[1].plot(t, np.hypot(st["omega_despun_rad_s"][:, 0], st["omega_despun_rad_s"][:, 1]))
        axes[1].set_ylabel("spin-axis rate, rad/s")
        if st["has_flywheel"]:
            axes[2].plot(t, st["flywheel_rate_rad_s"], color="C2")
            axes[2].set_ylabel("flywheel rate\nrel. to B, rad/s")
            axes[2].ticklabel_format(axis="y", useOffset=False)
        axes[-1].set_xlabel("simulated time, s")
        finish(fig, axes, "spin_rate")

        fig, axes = plt.subplots(1, 3, figsize=(13, 4))
        lt = st["momentum_total_n_m_s"]
        for i, c in enumerate("xyz"):
            axes[0].plot(t, lt[:, i], label=f"L_total,{c}")
        axes[0].set_ylabel("momentum in I, N m s")
        axes[0].set_title(prefix + "total momentum")
        axes[0].legend()
        vectors = [("momentum_hub_film_n_m_s", "|L hub+film|"),
                   ("momentum_flywheel_n_m_s", "|L flywheel|"),
                   ("momentum_total_n_m_s", "|L total|")]
        if not st["has_flywheel"]:
            vectors = vectors[::2]           # no flywheel: hub + film is the total
        for key, label in vectors:
            axes[1].plot(t, np.linalg.norm(st[key], axis=1), label=label)
        if st["has_flywheel"]:
            axes[1].set_yscale("log")        # the total is ~1e-3 of either part
        else:
            axes[1].ticklabel_format(axis="y", useOffset=False)
        axes[1].set_ylabel("magnitude, N m s")
        axes[1].set_title("magnitudes")
        axes[1].legend()
        if st["has_flywheel"]:
            axes[2].plot(t, _angle_deg(st["momentum_hub_film_n_m_s"], lt),
                         label="hub+film to total")
            axes[2].plot(t, _angle_deg(st["momentum_flywheel_n_m_s"], -lt),
                         label="flywheel to -total")
            axes[2].plot(t, _angle_deg(st["momentum_hub_film_n_m_s"],
                                       -st["momentum_flywheel_n_m_s"]),
                         label="hub+film to -flywheel")
            axes[2].set_title("the momentum triangle's angles")
        else:
            axes[2].plot(t, _angle_deg(lt, np.tile(lt[0], (len(lt), 1))),
                         label="total from its start")
            axes[2].set_title("direction of the total momentum")
        axes[2].set_ylabel("angle, deg")
        axes[2].legend()
        for ax in axes:
            ax.set_xlabel("simulated time, s")
        finish(fig, axes, "momentum")

    en = data.get("energy")
    if en is not None:
        fig, ax = plt.subplots(figsize=(8, 4))
        ax.step(en["t_s"], en["power_w"], where="pre", color="C0", alpha=0.25, lw=0.5,
                label="power in each period")
        if len(en["t_s"]) > 1:
            centres, mean_w = window_mean(en["t_s"], en["turn_energy_j"])
            ax.plot(centres, mean_w, color="C0", lw=2,
                    label=f"mean over {max(1, len(en['t_s']) // 100)} periods")
        ax.set_xlabel("simulated time, s")
        ax.set_ylabel("power, W (eq 21)", color="C0")
        ax.legend(loc="upper left", fontsize=8)
        ax2 = ax.twinx()
        ax2.plot(en["t_s"], en["turn_energy_j"] / 1e3, color="C1")
        ax2.set_ylabel("energy of the turn, kJ", color="C1")
        ax.set_title(prefix + f"power and energy ({en['turn_energy_j'][-1] / 1e3:.1f} kJ "
                     "in all)")
        finish(fig, ax, "power_energy")

    fm = data.get("film")
    if fm is not None:
        fig, axes = plt.subplots(1, 2, figsize=(12, 4))
        n = len(fm["t_s"])
        picks = sorted(set(np.linspace(0, n - 1, min(n, 6)).round().astype(int)))
        cmap = plt.get_cmap("viridis")
        for j, i in enumerate(picks):
            axes[0].plot(fm["radius_m"][i], fm["deflection_m"][i] * 1e3,
                         color=cmap(j / max(1, len(picks) - 1)), label=f"t = {fm['t_s'][i]:.0f} s")
        axes[0].set_xlabel("radius, m")
        axes[0].set_ylabel("deflection from the hub plane, mm")
        axes[0].set_title(prefix + "film deflection profile")
        axes[0].legend(fontsize=8)
        axes[1].plot(fm["t_s"], fm["edge_deflection_m"] * 1e3)
        axes[1].set_xlabel("simulated time, s")
        axes[1].set_ylabel("edge deflection, mm")
        axes[1].set_title("film edge")
        finish(fig, axes, "film", time_axes=[axes[1]])

    ap = data.get("applied")
    if ap is not None:
        fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
        axes[0].step(ap["t_s"], ap["width_rad"], where="post", alpha=0.25, lw=0.5,
                     label="each period")
        if len(ap["t_s"]) > 1:
            on = np.cumsum(np.where(ap["width_rad"] > 0, 1.0, 0.0))
            centres, duty = window_mean(np.arange(len(on), dtype=float), on)
            scale = ap["t_s"][1] - ap["t_s"][0]
            axes[0].plot(ap["t_s"][0] + centres * scale, duty * ap["width_rad"].max(), lw=2,
                         color="C0", label="duty cycle x widest sector")
        axes[0].legend(fontsize=8)
        axes[0].set_ylabel("sector angle held, rad")
        axes[0].set_title(prefix + "the reflectivity pattern the plant held")
        azimuth = np.where(ap["width_rad"] > 0, np.degrees(ap["center_azimuth_rad"]), np.nan)
        axes[1].plot(ap["t_s"], azimuth, ".", ms=2)
        axes[1].set_ylabel("sector centre azimuth\nin N, deg")
        axes[1].set_xlabel("simulated time, s")
        finish(fig, axes, "commands")
    return written
