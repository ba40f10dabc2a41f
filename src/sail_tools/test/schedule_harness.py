"""What the schedule tests share: the sail, the controller's longest schedule, the goals,
and the controller's supervisor fed as a lockstep plant feeds it."""

import math

from sail_controller.core.goals import Goal
from sail_controller.core.reorient_action import Strategy, Target
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_dynamics.core.models import make_plant

SAIL = SailParameters.from_mapping({"sector_angle_rad": math.pi})
MAX_SCHEDULE_S = 1000.0      # the controller node's default


def open_loop(angle_rad):
    return Goal(target_type=Target.TURN_ANGLE, strategy=Strategy.PAPER_OPEN_LOOP,
                target_turn_angle_rad=angle_rad, sector_angle_rad=math.pi)


def supervised(goal, model, flywheel, period_s):
    """The controller's supervisor on ``goal``, fed as a lockstep plant feeds it (a state
    at each schedule's end, and one every 10 s of simulated time inside): checks that
    every command's schedule ends where the next command starts and that the states
    inside get no command, but for one a period after the last instant heard (what a
    plant that lost the schedule publishes: it gets the schedule's command again);
    returns the commands and the feedback."""
    from sail_controller.supervision.goal_io import SupervisorSettings
    from sail_controller.supervision.goal_supervisor import GoalSupervisor

    period_ns, telemetry_ns = round(period_s * 1e9), 10 * 10**9
    sup = GoalSupervisor(SAIL, SupervisorSettings(control_period_s=period_s, feedback_every=1,
                                                  max_schedule_s=MAX_SCHEDULE_S,
                                                  closed_loop_schedules=True))
    sup.on_books_session("")
    # The plant's announcement: its longest schedule (none announced: every period).
    sup.on_plant_description("run", period_s, SAIL, SAIL, [], True, MAX_SCHEDULE_S)
    plant = make_plant(model, SAIL, flywheel)
    state, t_ns, covered_ns = plant.initial_state(), 0, 0
    safe = ReflectivityPattern.uniform(SAIL.reflectivity_high)
    sup.start_goal("g", goal, 0)
    commands, feedback, pattern, heard_ns = [], [], None, 0
    while True:
        obs = plant.observe(state, t_ns * 1e-9, plant.film_shape(state, safe)[1])
        out = sup.on_state(t_ns, obs, t_ns)
        feedback += [f for _, f in out.feedback]
        if t_ns < covered_ns:                    # telemetry
            again = [commands[-1]] if t_ns == heard_ns + period_ns else []
            assert out.commands == again, (t_ns, heard_ns, out.commands)
            out.commands.clear()
        heard_ns = t_ns
        for command in out.commands:
            assert command.stamp_ns == covered_ns == t_ns        # each schedule ends here
            covered_ns = command.next_ns or t_ns + period_ns
            commands.append(command)
            pattern = command.pattern
        if commands and commands[-1].hold:
            return commands, feedback
        assert out.commands or t_ns < covered_ns
        while True:                                              # the plant's periods
            state, _ = plant.step(state, pattern, period_s)
            t_ns += period_ns
            if t_ns >= covered_ns or t_ns % telemetry_ns == 0:
                break
