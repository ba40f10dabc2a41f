"""Graph tier, issue 15: hostile Reorient goals, drawn by hypothesis, sent by a plain rclpy
action client to the real controller beside a plant and a power monitor.

The goal service is the one input of the graph the raw-CDR fuzz (test_fuzz_cdr.py)
cannot reach: its requests travel on a DDS topic (``rq/...``) that an rclpy publisher
cannot name. So the messages are well formed and their values hostile: every target
type and strategy number, NaN, infinities, huge and tiny angles, zero and non-finite
spin axes, negative and overflowing allowances, non-finite budgets.

What must hold: every request is answered, every accepted goal ends, no node faults or
dies, and each goal's verdict is the ROS-free core's on the same numbers: where
:func:`sail_controller.core.goals.plan` refuses the goal from the plant's state (the
one the controller plans from: the plant waits for a command between goals), the
graph's result has that code and message, before anything moved; a goal the core
accepts is served (each is cancelled once under way, and moves the sail on a little).
"""

import math
import time

from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from fault_helpers import FaultGraph
from sail_controller.core.goals import plan
from sail_controller.core.reorient_action import ErrorCode, GoalError
from sail_controller.nodes.reorient_request import goal_of
from sail_core.params import SailParameters
from sail_msgs.action import Reorient
from sail_msgs.msg import SailState
from sail_ros_common import conversions as cv
from sail_ros_common import qos

EXAMPLES = 60
ARRIVE_TOL_RAD, RATE_TOL_RAD_S = 2e-3, 2e-5      # the controller's defaults, set here
MAX_GOAL_DURATION_S = 86400.0
TURN = {
    "name": "goal_fuzz", "model": "paper", "with_flywheel": False, "control_period_s": 0.5,
    "controller": {"arrive_tol_rad": ARRIVE_TOL_RAD, "rate_tol_rad_s": RATE_TOL_RAD_S,
                   "max_goal_duration_s": MAX_GOAL_DURATION_S},
    "plant": {"diagnostics_every": 1},      # a fresh status at every step
    "goal": {"target": "turn_angle", "turn_angle_rad": 0.5, "strategy": "closed_loop",
             "sector_angle_rad": "pi"},
}
ANSWER_S = 20.0          # wall s for a request's answer and an ended goal's result
SERVED_S = 0.3           # wall s after which a served goal is cancelled

ANY_FLOAT = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                      st.sampled_from([0.0, -0.0, 1e-300, 0.05, 0.5, math.pi, 2 * math.pi,
                                       1.5707963267948966, 1e300]))
VALID = {"target_type": Reorient.Goal.TARGET_TURN_ANGLE,
         "strategy": Reorient.Goal.STRATEGY_CLOSED_LOOP, "target_sun_angle_rad": 0.05,
         "target_turn_angle_rad": 0.05, "sector_angle_rad": math.pi, "energy_budget_j": 0.0,
         "axis": (0.0, 0.0, 1.0), "allowance": (0, 0)}
HOSTILE = {
    "target_type": st.sampled_from([0, 1, 2, 3, 4, 255]),
    "strategy": st.sampled_from([0, 1, 2, 3, 4, 5, 6, 255]),
    "target_sun_angle_rad": ANY_FLOAT, "target_turn_angle_rad": ANY_FLOAT,
    "sector_angle_rad": ANY_FLOAT, "energy_budget_j": ANY_FLOAT,
    "axis": st.tuples(ANY_FLOAT, ANY_FLOAT, ANY_FLOAT),
    "allowance": st.tuples(st.integers(-2**31, 2**31 - 1), st.integers(0, 2**32 - 1)),
}


@st.composite
def goals(draw):
    """A served goal with none, one, a few or all of its fields hostile."""
    names = draw(st.one_of(st.just([]), st.lists(st.sampled_from(sorted(HOSTILE)),
                                                 min_size=1, max_size=3, unique=True),
                           st.just(sorted(HOSTILE))))
    fields = dict(VALID, **{name: draw(HOSTILE[name]) for name in names})
    axis, allowance = fields.pop("axis"), fields.pop("allowance")
    msg = Reorient.Goal(**fields)
    msg.target_spin_axis.x, msg.target_spin_axis.y, msg.target_spin_axis.z = axis
    msg.time_allowance.sec, msg.time_allowance.nanosec = allowance
    return msg


def core_verdict(sc, msg, state):
    """(code, message) of the core's refusal of ``msg`` from the plant's ``state`` (a
    SailState, converted as the controller converts it), or None where it plans a law."""
    try:
        plan(goal_of(msg), cv.observation(state), SailParameters.from_mapping(sc.parameters),
             sc.control_period_s, ARRIVE_TOL_RAD, RATE_TOL_RAD_S, MAX_GOAL_DURATION_S)
    except GoalError as exc:
        return int(exc.code), str(exc)
    return None


def test_hostile_goals_are_each_answered_and_judged_as_the_core_judges_them(tmp_path):
    with FaultGraph(dict(TURN), tmp_path / "goals") as fg:
        states = []
        fg.node.create_subscription(SailState, "sail_state", states.append, qos.LATCHED)
        judged = []                      # (goal message, the core's verdict, its result)

        def wait(future, what):
            fg.spin_until(future.done, ANSWER_S, what)
            return future.result()

        def plant_idle():
            """The plant waits for a command: its status (a fresh one) says it never
            stepped or holds the uniform film a cancelled goal left it (idle), at the
            instant of the newest state, the one the controller plans the next goal from."""
            fg.diagnostics.pop("sail/plant", None)
            fg.spin_until(lambda: states and (fg.value("sail/plant", "idle") == "True"
                                              or fg.value("sail/plant", "periods") == "0")
                          and fg.value("sail/plant", "time_s")
                          == f"{cv.stamp_ns(states[-1].header.stamp) / 1e9:.9f}",
                          ANSWER_S, "the plant to wait for a command")

        # No shrinking: a failing example is reported as drawn (each costs a goal).
        @settings(max_examples=EXAMPLES, derandomize=True, database=None, deadline=None,
                  suppress_health_check=list(HealthCheck), phases=(Phase.generate,))
        @given(goals())
        def send(msg):
            plant_idle()                 # a goal refused at once leaves one step too
            verdict = core_verdict(fg.sc, msg, states[-1])
            handle = fg.send_goal(msg, timeout_s=ANSWER_S)
            result = handle.get_result_async()
            # A refused goal ends at once; a served one is cancelled once under way.
            end = time.monotonic() + SERVED_S
            while not result.done() and time.monotonic() < end:
                fg.executor.spin_once(timeout_sec=0.02)
            if not result.done():
                wait(handle.cancel_goal_async(), "a cancel to be answered")
            judged.append((msg, verdict, wait(result, "an accepted goal to end").result))

        send()
        faults = fg.value("sail/controller", "callback_faults")
        fg.graph.check()
    assert faults == "0", faults
    served = 0
    for msg, verdict, result in judged:
        code, message = result.error_code, result.error_msg
        if verdict is not None:
            assert (code, message) == verdict, msg
        else:
            served += 1
            assert code not in (ErrorCode.INVALID_GOAL, ErrorCode.INFEASIBLE), (msg, message)
    # The draw reached both sides of the verdict.
    assert 0 < served < len(judged), served
