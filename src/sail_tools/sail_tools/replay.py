"""`./sail replay FILE.mcap`: what a recording holds, read with mcap-ros2-support alone.

Decodes from the schemas embedded in the file (no sail_msgs import), so it reads any
recording of the ``ros2`` profile. Prints the topics with their types, message counts and
simulated-time span, and the turn as the recording shows it: the last sail state, the
energy books, the commands. ``--json`` prints one object; ``--plots DIR`` also draws the
run's figures (:mod:`.plots`) from the file.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from sail_core.units import NS_PER_S as NS
from sail_ros_common.conversions import PHASE_NAMES

from .cli import ArgumentParser, CliError, output_dir
from .recording import RecordingError, check_recording, read_messages, stamp_s


def summarize(path: "str | Path") -> dict:
    """Topics (type, count, simulated-time span) and the turn as recorded."""
    from mcap.reader import make_reader

    path = check_recording(path)
    with open(path, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        summary = reader.get_summary()
    if summary is None or summary.statistics is None:
        raise RecordingError(f"{path}: the MCAP file has no summary (was the recording "
                             "closed? a recorder stopped by SIGKILL leaves none)")
    stats = summary.statistics
    topics = {}
    for cid, channel in sorted(summary.channels.items(), key=lambda kv: kv[1].topic):
        schema = summary.schemas.get(channel.schema_id)
        topics[channel.topic] = {"type": schema.name if schema else "",
                                 "messages": stats.channel_message_counts.get(cid, 0)}
    out = {"file": str(path), "size_bytes": path.stat().st_size,
           "profile": header.profile, "library": header.library,
           "messages": stats.message_count,
           "start_s": stats.message_start_time / NS, "end_s": stats.message_end_time / NS,
           "topics": topics}
    turn = {}
    last = {}
    applied_energy = {"area_time_m2_s": 0.0, "periods": 0}
    wanted = [t for t in ("/sail_state", "/energy", "/reflectivity_applied",
                          "/reorient/_action/feedback") if t in topics]
    for topic, _t, msg in read_messages(path, wanted):
        last[topic] = msg
        if topic == "/reflectivity_applied":
            applied_energy["area_time_m2_s"] += msg.switched_area_m2 * msg.period_s
            applied_energy["periods"] += 1
    if "/sail_state" in last:
        s = last["/sail_state"]
        turn.update(last_state_time_s=stamp_s(s.header.stamp), model=s.model,
                    has_flywheel=s.has_flywheel, sun_angle_rad=s.sun_angle_rad,
                    turned_angle_rad=s.turned_angle_rad, spin_rate_rad_s=s.spin_rate_rad_s,
                    transverse_rate_rad_s=math.hypot(s.omega_despun_rad_s.x,
                                                     s.omega_despun_rad_s.y))
    if "/energy" in last:
        e = last["/energy"]
        turn.update(energy_j=e.energy_j, turn_energy_j=e.turn_energy_j)
    if applied_energy["periods"]:
        turn.update(periods_applied=applied_energy["periods"],
                    switched_area_time_m2_s=applied_energy["area_time_m2_s"])
    if "/reorient/_action/feedback" in last:
        fb = last["/reorient/_action/feedback"].feedback
        turn.update(last_feedback_remaining_error_rad=fb.remaining_error_rad,
                    last_feedback_phase=fb.phase)
    out["turn"] = turn
    return out


def format_text(s: dict) -> str:
    width = max([len(t) for t in s["topics"]] + [5])
    lines = [f"{s['file']}: {s['size_bytes'] / 1e6:.2f} MB, profile '{s['profile']}', "
             f"written by {s['library']}",
             f"{s['messages']} messages, simulated time {s['start_s']:.1f} s to "
             f"{s['end_s']:.1f} s", "",
             f"  {'topic':<{width}}  {'messages':>8}  type"]
    for topic, t in s["topics"].items():
        lines.append(f"  {topic:<{width}}  {t['messages']:>8}  {t['type']}")
    t = s["turn"]
    if t:
        lines += ["", "the turn, as recorded:"]
        rows = []
        if "last_state_time_s" in t:
            rows += [("last state at", f"{t['last_state_time_s']:.2f} s (simulated)"),
                     ("model", t["model"] + (" + flywheel" if t["has_flywheel"] else "")),
                     ("sun angle", f"{t['sun_angle_rad']:.5f} rad"),
                     ("turned angle", f"{t['turned_angle_rad']:.5f} rad"),
                     ("spin rate", f"{t['spin_rate_rad_s']:.6f} rad/s"),
                     ("transverse rate", f"{t['transverse_rate_rad_s']:.3e} rad/s")]
        if "energy_j" in t:
            rows += [("energy (books)", f"{t['energy_j'] / 1e3:.3f} kJ, of it the last "
                      f"turn {t['turn_energy_j'] / 1e3:.3f} kJ")]
        if "periods_applied" in t:
            rows += [("periods applied", str(t["periods_applied"])),
                     ("switched area x time", f"{t['switched_area_time_m2_s']:.6g} m^2 s")]
        if "last_feedback_phase" in t:
            rows += [("last feedback", f"{t['last_feedback_remaining_error_rad']:.5f} rad "
                      f"to go, phase {PHASE_NAMES.get(t['last_feedback_phase'], '?')}")]
        w = max(len(k) for k, _ in rows)
        lines += [f"  {k:<{w}}  {v}" for k, v in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = ArgumentParser(prog="./sail replay", description=__doc__.split("\n\n")[0])
    parser.add_argument("recording", help="FILE.mcap (a run folder's recording.mcap)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--plots", metavar="DIR", default=None,
                        help="also draw the run's figures from the recording into DIR")
    parser.add_argument("--title", default="", help="--plots: prefix of each figure's title")
    args = parser.parse_args(argv)
    try:
        if args.plots:
            output_dir(args.plots, "--plots")
        s = summarize(args.recording)
        if args.plots:
            from .plots import make_plots
            s["plots"] = [str(p) for p in make_plots(args.recording, Path(args.plots),
                                                       title=args.title)]
    except (RecordingError, CliError) as exc:
        print(f"replay: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:       # a damaged file: say which, not a traceback
        print(f"replay: {args.recording}: cannot read the recording: "
              f"{' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(s))
    else:
        print(format_text(s))
        for p in s.get("plots", []):
            print(f"  wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
