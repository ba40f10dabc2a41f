"""The run report: one self-contained ``report.html`` that any browser opens offline.

It holds the run's summary (``summary.json``), interactive plots of the quantities of
the PNGs (:mod:`.plots`, from the same series: :func:`.plots.load_series`), and a 3-D
animation of the turn drawn from the recording: at each shown instant the film's panels
coloured by the reflectivity they hold, and the spin axis, sun line, target axis and
momentum vectors, from the recorded ``/sail_state`` and ``/reflectivity_applied`` through
:mod:`.view`, the code the markers node draws with. The film's geometry and the target
come from the run's ``sail_markers.yaml``.

No network: the page's script and style are inlined from ``report_assets/`` of this
package, and the data is embedded as JSON.
"""

from __future__ import annotations

import bisect
import html
import json
import math
from pathlib import Path

import numpy as np

from .plots import load_series, window_mean
from .recording import read_messages
from .view import FilmGeometry, momentum_scale_m_per_n_m_s, view_frame

ASSETS = Path(__file__).with_name("report_assets")
MAX_FRAMES = 300
MAX_POINTS = 2000
REPORT_FILE = "report.html"


def _round(x, digits: int = 6):
    """Floats to ``digits`` significant digits, for a smaller page; None for NaN."""
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_round(v, digits) for v in x]
    x = float(x)
    if not math.isfinite(x):
        return None
    return float(f"{x:.{digits}g}")


def _thin(t, *ys, limit: int = MAX_POINTS):
    step = max(1, math.ceil(len(t) / limit))
    idx = np.r_[np.arange(0, len(t), step), len(t) - 1] if len(t) else np.arange(0)
    idx = np.unique(idx)
    return [_round(np.asarray(t)[idx])] + [_round(np.asarray(y)[idx]) for y in ys]


def _chart(title: str, y_label: str, series) -> dict:
    out = []
    for name, t, y in series:
        tt, yy = _thin(t, y)
        out.append({"name": name, "t": tt, "y": yy})
    return {"title": title, "yLabel": y_label, "series": out}


def charts(data: dict) -> list:
    """The interactive plots: the quantities of the PNGs, against simulated time."""
    out = []
    s, e, a, f = (data.get(k) for k in ("state", "energy", "applied", "film"))
    if s:
        t = s["t_s"]
        out.append(_chart("Angles", "rad", [("sun angle", t, s["sun_angle_rad"]),
                                             ("turned angle", t, s["turned_angle_rad"])]))
        transverse = np.hypot(s["omega_despun_rad_s"][:, 0], s["omega_despun_rad_s"][:, 1])
        out.append(_chart("Spin-axis rate", "rad/s", [("transverse rate of z_B", t,
                                                        transverse)]))
        rates = [("spin rate", t, s["spin_rate_rad_s"])]
        if s["has_flywheel"]:
            rates.append(("flywheel rate (relative to B)", t, s["flywheel_rate_rad_s"]))
        out.append(_chart("Spin and flywheel rates", "rad/s", rates))
        out.append(_chart("Momentum magnitudes", "N m s", [
            (name, t, np.linalg.norm(s[f"momentum_{key}_n_m_s"], axis=1))
            for name, key in (("hub + film", "hub_film"), ("flywheel", "flywheel"),
                              ("total", "total"))]))
    if e:
        centres, mean_power = window_mean(e["t_s"], e["turn_energy_j"])
        out.append(_chart("Power (eq 21)", "W", [("each period", e["t_s"], e["power_w"]),
                                                 ("mean", centres, mean_power)]))
        out.append(_chart("Energy of the turn", "J", [("turn energy", e["t_s"],
                                                       e["turn_energy_j"])]))
    if f:
        out.append(_chart("Film edge deflection", "m", [("edge deflection", f["t_s"],
                                                          f["edge_deflection_m"])]))
    if a:
        out.append(_chart("Sector held", "rad", [
            ("width", a["t_s"], a["width_rad"]),
            ("centre azimuth (N)", a["t_s"], np.mod(a["center_azimuth_rad"], 2 * math.pi))]))
    return out


def animation(recording, geometry: FilmGeometry, target_axis) -> dict:
    """The 3-D frames: at most MAX_FRAMES instants, each a state and the pattern held
    from it (the applied report whose period, or a schedule's interval, holds the
    state's stamp), as :func:`.view.view_frame` gives them."""
    from sail_ros_common import conversions as cv

    states, applied = {}, {}
    for topic, _t, m in read_messages(recording, ["/sail_state", "/reflectivity_applied"]):
        stamp = cv.stamp_ns(m.header.stamp)
        (states if topic == "/sail_state" else applied)[stamp] = m
    starts = sorted(applied)
    held = {}
    for stamp in states:
        k = bisect.bisect_right(starts, stamp) - 1
        if k >= 0 and stamp < starts[k] + round(applied[starts[k]].period_s * 1e9):
            held[stamp] = applied[starts[k]]
    stamps = sorted(held)
    if not stamps:
        return {"frames": []}
    first = cv.observation(states[stamps[0]])
    scale = momentum_scale_m_per_n_m_s(first, geometry)
    step = max(1, math.ceil(len(stamps) / MAX_FRAMES))
    frames = []
    for stamp in stamps[::step] + ([stamps[-1]] if (len(stamps) - 1) % step else []):
        frame = view_frame(cv.observation(states[stamp]), cv.pattern(held[stamp]),
                           geometry, scale, target_axis)
        frames.append({"t": _round(frame.time_s), "q": _round(frame.q_despun_to_inertial, 9),
                       "phase": _round(frame.spin_phase_rad, 9),
                       "rho": _round(frame.panel_reflectivity, 3),
                       "axes": {k: _round(v) for k, v in frame.axes_inertial_m.items()}})
    return {"filmRadius": geometry.film_radius_m, "hubRadius": geometry.hub_radius_m,
            "panels": geometry.panel_count, "frames": frames}


def _markers_parameters(run_dir: Path) -> "tuple[FilmGeometry, object]":
    import yaml

    from sail_core.params import SailParameters

    path = run_dir / "sail_markers.yaml"
    values = {}
    if path.is_file():
        values = (yaml.safe_load(path.read_text()) or {}).get("sail_markers", {}) \
            .get("ros__parameters", {})
    defaults = SailParameters()
    geometry = FilmGeometry(values.get("film_radius_m", defaults.film_radius_m),
                            values.get("hub_radius_m", defaults.hub_radius_m),
                            int(values.get("panel_count", defaults.panel_count)))
    target = values.get("target_axis")
    return geometry, (target if target and any(target) else None)


SUMMARY_ROWS = (("scenario", "scenario", "{}"), ("model", "model", "{}"),
                ("with flywheel", "with_flywheel", "{}"), ("result", "error", "{}"),
                ("turn time", "turn_time_s", "{:.2f} s"), ("energy", "energy_j", "{:.1f} J"),
                ("final error", "final_error_rad", "{:.3e} rad"),
                ("final rate", "final_rate_rad_s", "{:.3e} rad/s"),
                ("sector angle", "sector_angle_rad", "{:.4f} rad"),
                ("real-time factor", "real_time_factor", "{:.0f}"))


def write_report(recording: "str | Path", run_dir: "str | Path", summary: dict) -> Path:
    """Write ``run_dir/report.html`` for the run whose recording and summary these are."""
    run_dir = Path(run_dir)
    geometry, target = _markers_parameters(run_dir)
    rows = []
    for label, key, fmt in SUMMARY_ROWS:
        if summary.get(key) is not None:
            value = summary[key]
            text = fmt.format(value) if not (isinstance(value, float) and
                                             not math.isfinite(value)) else "unknown"
            rows.append((label, text))
    if summary.get("error_msg"):
        rows.append(("message", summary["error_msg"]))
    payload = {"title": summary.get("scenario", run_dir.name), "summary": rows,
               "charts": charts(load_series(recording)),
               "animation": animation(recording, geometry, target)}
    data = json.dumps(payload, separators=(",", ":")).replace("</", "<\\/")
    page = (ASSETS / "report.html").read_text(encoding="utf-8")
    page = page.replace("/*STYLE*/", (ASSETS / "report.css").read_text(encoding="utf-8"))
    page = page.replace("/*SCRIPT*/", (ASSETS / "report.js").read_text(encoding="utf-8"))
    page = page.replace("/*DATA*/", data).replace("TITLE", html.escape(payload["title"]))
    out = run_dir / REPORT_FILE
    out.write_text(page, encoding="utf-8")
    return out
