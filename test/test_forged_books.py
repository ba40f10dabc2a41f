"""Graph tier, issue 15: the books believe only the plant and the power monitor.

A plain rclpy node forges what the books are made of, during a closed-loop turn of real
node processes: applied-command reports on ``reflectivity_applied`` (the plant's) and
energy reports on ``energy`` (the monitor's). The findings, on 093c90e:

- one applied report of 1000 s x 1e9 m^2 took the books to 7 TJ;
- area-0 reports stamped ahead of the plant erased most of a turn's energy: booked
  first (the books jumped over the unreported time), they made the plant's real reports
  of those periods "duplicates";
- forged energy reports gave the goal a result of about -1 GJ.

The references: eq (21) summed over what the plant itself reported applying (the
monitor's compensated sum agrees with a plain sum to 1e-9), and, for the goal's
energy, the power monitor's own reports (its total is never below a goal's share).
A goal whose books had a second writer ends CONTESTED, never NONE: its energy then
cannot be compared with the clean run of the turn, which it stops short of.
"""

import math

import pytest
import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from fault_helpers import FaultGraph
from sail_msgs.action import Reorient
from sail_msgs.msg import AppliedReflectivity, EnergyReport

W_S = 7.0                        # the paper's switching_power_w_m2, W/m^2
PERIOD_S = 0.5
PERIOD_NS = 500_000_000
BOOKS_REL = 1e-9                 # the monitor's compensated sum against a plain sum
FORGED_BUDGET_W = 1.0            # marks the forger's energy reports (the monitor's: 1e4 W)
MONITOR = "sail/power_monitor"

# A closed-loop turn of the paper model: 0.5 rad in 0.5 s periods, about 500 periods,
# so that the forgery lands in its accelerating phase (a pi sector switched).
TURN = {
    "name": "forged_books_turn", "model": "paper", "with_flywheel": False,
    "control_period_s": PERIOD_S,
    "goal": {"target": "turn_angle", "turn_angle_rad": 0.5, "strategy": "closed_loop",
             "sector_angle_rad": "pi"},
}
BOOKS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)


def forger_node(fg):
    """A plain rclpy node of its own name on the graph's domain."""
    node = rclpy.create_node("forger", context=fg.context)
    fg.executor.add_node(node)
    return node


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def applied(start_ns: int, period_s: float, area_m2: float, run_id: str):
    msg = AppliedReflectivity()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(start_ns, 1_000_000_000)
    msg.header.frame_id = "despun"
    msg.width_rad, msg.reflectivity_inside, msg.reflectivity_outside = math.pi, 0.0, 0.9
    msg.source = "/controller"
    msg.switched_area_m2, msg.period_s, msg.plant_run_id = area_m2, period_s, run_id
    return msg


def key(msg) -> tuple:
    return (msg.plant_run_id, stamp_ns(msg), msg.period_s, msg.switched_area_m2)


def plant_energy_j(heard: set, forged: set, before_ns: int) -> float:
    """Eq (21) over the plant's own reports that start before ``before_ns``: all that
    were heard on the topic but the forger's (``forged``; a plant's report equal to a
    forged one has no area, so nothing to add)."""
    return sum(W_S * area * period_s for _, t, period_s, area in heard - forged
               if t < before_ns)


def forged_periods_booked_j(reports, heard: set, forged: set) -> list:
    """The plant's energy of each period the monitor booked from a forged report, J: its
    report closing the period says power 0 (the forger's area) while the plant's own
    report of that period switched film. A forger that lags the monitor sends its
    'ahead' reports for the very periods the monitor books next: first come, they are
    booked, and nothing can tell them from the plant's (rclpy names no message's
    writer); the plant's then are conflicts, which the monitor must say."""
    plant_area_m2 = {t: area for _, t, _, area in heard - forged}
    power_at_end_w = {stamp_ns(r): r.power_w for r in reports}
    return [W_S * plant_area_m2[t] * period_s for _, t, period_s, _ in forged
            if plant_area_m2.get(t, 0.0) > 0.0
            and power_at_end_w.get(t + round(period_s * 1e9)) == 0.0]


def forge_applied_during_turn(tmp_path, forge):
    """Run the turn with the forger's writer on ``reflectivity_applied`` matched before
    the goal; each time the plant has applied 3 more periods (the first just after the
    goal came), ``forge(pub, latest_start_ns, run_id)`` publishes and returns what it
    sent. Returns (result, the monitor's energy_j, the plant's own energy of the periods
    booked up to the end of its books, the monitor's status: energy_j and booked_to_s of
    one status, with ``unbooked_s``: the plant's time the books have no report of, the
    plant's energy of the forged periods booked, and the starts of the forged periods
    whose plant report says otherwise)."""
    with FaultGraph(dict(TURN), tmp_path) as fg:
        heard, forged = set(), set()
        fg.node.create_subscription(AppliedReflectivity, "reflectivity_applied",
                                    lambda m: heard.add(key(m)), BOOKS_QOS)
        forger = forger_node(fg)
        pub = forger.create_publisher(AppliedReflectivity, "reflectivity_applied", BOOKS_QOS)
        fg.spin_until(lambda: pub.get_subscription_count() >= 3, 20.0, "the power monitor")
        before = set(heard)
        handle = fg.send_goal()
        sent = []

        def attack():
            new = [t for _, t, _, _ in heard - before - forged]
            if new and (not sent or max(new) >= sent[-1] + 3 * PERIOD_NS):
                run_id = next(iter(heard - before - forged))[0]
                forged.update(key(m) for m in forge(pub, max(new), run_id))
                sent.append(max(new))
        result = fg.result(handle, during=attack)

        def caught_up():
            status = fg.diagnostics.get(MONITOR)
            values = {kv.key: kv.value for kv in status.values} if status else {}
            booked_ns = round(float(values.get("booked_to_s", "0")) * 1e9)
            return (values, booked_ns) if booked_ns >= last_ns else None
        fg.spin_for(1.0)                   # the plant's last periods, if it ran on
        last_ns = max(t for _, t, _, _ in heard - forged) + PERIOD_NS
        values, booked_ns = fg.spin_until(caught_up, 20.0, "the monitor to book the last period")
        fg.spin_until(lambda: any(stamp_ns(r) >= booked_ns for r in fg.reports), 20.0,
                      "the monitor's report of its last period")
        # A plant period the monitor never booked (no report at its end) is a gap, which
        # the monitor must say (gap_s): under two CPU burners the monitor matched the
        # forger's writer before the plant's, booked the forged period after the plant's
        # first one, and called the first a gap. The reference is the booked periods'.
        ends = {stamp_ns(r) for r in fg.reports}
        unbooked = {t for _, t, p, _ in heard - forged
                    if t < booked_ns and t + round(p * 1e9) not in ends}
        reference = plant_energy_j(heard, forged | {k for k in heard if k[1] in unbooked},
                                   booked_ns)
        values = dict(values, unbooked_s=sum(p for _, t, p, _ in heard - forged
                                             if t in unbooked))
        fg.graph.check()
        forger.destroy_node()
        taken_j = forged_periods_booked_j(fg.reports, heard, forged)
        plant_area_m2 = {t: area for _, t, _, area in heard - forged}
        differ = [t for _, t, _, area in forged if plant_area_m2.get(t, area) != area]
    assert sent, "the forgery did not land during the turn"
    return result, float(values["energy_j"]), reference, values, taken_j, differ


def test_one_forged_applied_report_of_1000_s_and_1e9_m2_is_refused(tmp_path):
    """Finding 1: reports of 1000 s x 1e9 m^2 (in the old ranges), stamped within the
    stamp window, took the books to 7 TJ each. They are neither of the plant's control
    period nor at most the film's area."""
    def forge(pub, latest_ns, run_id):
        msg = applied(latest_ns + 3 * PERIOD_NS, 1000.0, 1e9, run_id)
        pub.publish(msg)
        return [msg]

    result, books_j, reference, values, _, _ = forge_applied_during_turn(tmp_path, forge)
    # Reference: eq (21) over the plant's own reports (7 TJ was the forger's).
    assert books_j == pytest.approx(reference, rel=BOOKS_REL), (books_j, reference)
    assert int(values["refused_implausible"]) >= 1
    # While the forger writes reflectivity_applied the books are contested: the goal
    # ends CONTESTED naming it, never NONE on books a forger wrote in.
    assert result.error_code == Reorient.Result.CONTESTED, result.error_msg
    assert math.isnan(result.energy_j) or 0.0 <= result.energy_j <= books_j


@pytest.mark.parametrize("ahead", [(3, 4), (1,)], ids=["3_and_4_ahead", "the_next"])
def test_area_0_reports_stamped_ahead_of_the_plant_erase_no_energy_unsaid(tmp_path, ahead):
    """Finding 2: area-0 reports stamped 3 and 4 periods ahead of the plant (within the
    monitor's 2 s stamp window), again every 3 periods: booked first, they made the
    plant's real reports of those periods duplicates. Ahead of the monitor's books, each
    is refused now: it does not start where the plant run's last period ended.

    The race (the project's CI on 50b03ba, 42 % of the turn's energy gone, nothing said):
    the forger (this process) saw the plant's reports three periods late, so its 'ahead'
    reports were of exactly the periods the monitor booked next. No check of a report's
    content can tell them from the plant's; the plant's own reports of those periods are
    then ``conflicting`` (refused, counted, ERROR on /diagnostics). So the
    books are the plant's own, less only the periods the forger took, each said. The
    case ``the_next`` forges the period after the last the plant reported, so that the
    two reports of one period meet every time (in either order), not only when this
    process lags."""
    def forge(pub, latest_ns, run_id):
        msgs = [applied(latest_ns + k * PERIOD_NS, PERIOD_S, 0.0, run_id) for k in ahead]
        for msg in msgs:
            pub.publish(msg)
        return msgs

    result, books_j, reference, values, taken_j, differ = forge_applied_during_turn(
        tmp_path, forge)
    # Reference: eq (21) over the plant's own reports, less those the forger took.
    assert books_j == pytest.approx(reference - math.fsum(taken_j), rel=BOOKS_REL), \
        (books_j, reference, taken_j, values)
    assert int(values["periods_conflicting"]) >= len(taken_j)
    assert int(values["refused_conflicting"]) >= len(taken_j)
    # Each forged report of a period whose plant report says otherwise is refused (not
    # contiguous, ahead of the books) or meets that report: whichever came second is the
    # conflict. (Under load the goal ended CONTESTED at its first period, the plant
    # then applied the uniform film, area 0: its report equalled the forged one, a
    # replay, nothing to refuse or take.)
    if differ:
        assert int(values["refused_not_contiguous"]) + int(values["refused_conflicting"]) \
            >= 1, values
    if ahead == (1,) and differ:
        # Forged for the very period the plant reports next: the forger wins the race or
        # loses it (a fresh-clone CI: lost every time), a conflict either way.
        assert int(values["periods_conflicting"]) >= 1, values
    assert float(values["gap_s"]) == pytest.approx(values["unbooked_s"], abs=1e-9)
    assert result.error_code == Reorient.Result.CONTESTED, result.error_msg
    assert "reflectivity_applied" in result.error_msg or "books" in result.error_msg
    assert math.isnan(result.energy_j) or 0.0 <= result.energy_j <= books_j


def test_forged_energy_reports_never_make_a_goal_result(tmp_path):
    """Finding 3: energy reports forged for the monitor's stamps (a huge total, then
    nothing, one period ahead) gave a goal result of about -1 GJ. Only the monitor's
    announced books session is believed."""
    with FaultGraph(dict(TURN), tmp_path) as fg:
        forger = forger_node(fg)
        forged, pubs = [], []

        def forge():
            real = [r for r in fg.reports if r.power_budget_w != FORGED_BUDGET_W]
            if len(real) < 20:
                return
            if not pubs:                   # a writer that comes mid-turn
                pubs.append(forger.create_publisher(EnergyReport, "energy", BOOKS_QOS))
            pub = pubs[0]
            for report in real[len(forged):]:
                t = stamp_ns(report)
                for at_ns, energy_j in ((t, 1e9 - 1e6 * len(forged)), (t + PERIOD_NS, 0.0)):
                    msg = EnergyReport(power_w=0.0, energy_j=energy_j, turn_energy_j=0.0,
                                       switched_area_m2=0.0, power_budget_w=FORGED_BUDGET_W)
                    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(at_ns, 10**9)
                    pub.publish(msg)
                forged.append(t)
        handle = fg.send_goal()
        result = fg.result(handle, during=forge)
        fg.spin_for(0.5)
        real = [r for r in fg.reports if r.power_budget_w != FORGED_BUDGET_W]
        refused = fg.value("sail/controller", "refused_unannounced")
        forger.destroy_node()
    assert forged, f"no report was forged during the turn: {result}"
    # Reference: the monitor's own reports. A goal's energy is a difference of its
    # totals: at least 0, at most the last total.
    most_j = max(r.energy_j for r in real) * (1 + BOOKS_REL)
    assert math.isnan(result.energy_j) or 0.0 <= result.energy_j <= most_j, result.energy_j
    assert result.error_code != Reorient.Result.NONE, result.error_msg
    assert int(refused or 0) > 0
