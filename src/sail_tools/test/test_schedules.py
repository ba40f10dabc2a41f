"""Command schedules (issue 13): a law that knows how long its decision stands is
commanded for that long, and the plant steps through it without a rendezvous
(``ReflectivityCommand.next_command_at``). ROS-free: the campaign's loop
(:func:`sail_tools.closed_loop.fly_goal`) flown with and without them, and each
horizon checked against the decisions every period would have made.

References: the every-period loop of the same goal on the same plant (the turn as the
graph flew it before schedules); and the horizon's own claim, that no decision it
skips would have differed."""


import numpy as np
import pytest
from schedule_harness import MAX_SCHEDULE_S, SAIL, open_loop, supervised

from sail_controller.core import laws
from sail_controller.core.goals import plan
from sail_controller.core.reorient_action import ErrorCode
from sail_controller.supervision.goal_io import Actions, SupervisorSettings
from sail_controller.supervision.goal_supervisor import GoalSupervisor
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_dynamics.core.models import make_plant
from sail_tools import closed_loop
from sail_tools.closed_loop import fly_goal, starting_observation


def flown(monkeypatch, plant, goal, period_s, max_schedule_s):
    """fly_goal, and how many times the law decided."""
    decisions = []
    real_plan = closed_loop.plan

    def counting_plan(*args, **kwargs):
        chosen = real_plan(*args, **kwargs)
        decide = chosen.law.decide
        chosen.law.decide = lambda obs: decisions.append(obs.time_s) or decide(obs)
        return chosen

    monkeypatch.setattr(closed_loop, "plan", counting_plan)
    return fly_goal(plant, goal, period_s, max_schedule_s=max_schedule_s), len(decisions)


def test_table1s_turn_with_schedules_is_bit_identical_with_a_few_dozen_decisions(monkeypatch):
    """Table 1's lambda = pi turn at 10 Hz (6774 periods): the paper's model holds one
    sector all the way, so the schedules change nothing but the count of decisions."""
    every, decided_every = flown(monkeypatch, make_plant("paper", SAIL, False),
                                 open_loop(1.0), 0.1, 0.0)
    scheduled, decided = flown(monkeypatch, make_plant("paper", SAIL, False),
                               open_loop(1.0), 0.1, MAX_SCHEDULE_S)
    assert scheduled == every                    # time, energy, final error and rate: bits
    assert every.time_s == pytest.approx(677.4, abs=1e-9)
    assert decided_every == 6775                 # each period, and the last that ends it
    assert decided <= 60, decided


def test_the_3d_flywheel_sails_schedule_ends_in_the_same_period_within_1e_4_rad(monkeypatch):
    """The 3-D sail with its flywheel (the paper's Table 2 profile, 1 rad, 1 s periods):
    the frame N turns slowly, so a schedule holds the sector of its first period where
    the every-period profile follows N (to ~2e-5 rad a period). The turn ends in the same
    period with the same energy (the switched area does not depend on the sector's
    azimuth); the final error moves by less than 1e-4 rad (measured: 3e-5)."""
    every, decided_every = flown(monkeypatch, make_plant("multibody", SAIL, True),
                                 open_loop(1.0), 1.0, 0.0)
    scheduled, decided = flown(monkeypatch, make_plant("multibody", SAIL, True),
                               open_loop(1.0), 1.0, MAX_SCHEDULE_S)
    assert scheduled.time_s == every.time_s
    assert scheduled.energy_j == pytest.approx(every.energy_j, rel=1e-12)
    assert abs(scheduled.final_error_rad - every.final_error_rad) < 1e-4
    assert decided < decided_every / 10, (decided, decided_every)


def every_period_decisions(plant, goal, period_s, model_params):
    """The decisions of the every-period loop, each with the horizon it would have given."""
    state, t = plant.initial_state(), 0.0
    safe = ReflectivityPattern.uniform(plant.params.reflectivity_high)
    law = plan(goal, starting_observation(plant), model_params, period_s, 1e-3, 1e-5).law
    out = []
    while True:
        obs = plant.observe(state, t, plant.film_shape(state, safe)[1])
        decision = law.decide(obs)
        out.append((decision, int(law.horizon_s(obs, decision) * 1e9) // round(period_s * 1e9)))
        if decision.done:
            return out
        state, _ = plant.step(state, decision.pattern, period_s)
        t = round((t + period_s) * 1e9) * 1e-9


@pytest.mark.parametrize("model, flywheel, angle_rad, period_s", [
    ("paper", False, 0.5, 0.5), ("multibody", True, 0.5, 1.0)])
@pytest.mark.parametrize("inertia_scale", [1.0, 0.9])
def test_no_decision_a_horizon_skips_would_have_differed(model, flywheel, angle_rad,
                                                         period_s, inertia_scale):
    """Each period's horizon h, against the decisions of the h - 1 periods it skips: the
    same phase and not done (the paper's model: the same pattern too). Also for a sail
    10 % lighter than the controller's model (it turns faster than the model says)."""
    sail = SailParameters.from_mapping({
        "inertia_transverse_kg_m2": SAIL.inertia_transverse_kg_m2 * inertia_scale,
        "inertia_spin_kg_m2": SAIL.inertia_spin_kg_m2 * inertia_scale,
        "sail_inertia_kg_m2": SAIL.sail_inertia_kg_m2 * inertia_scale}, base=SAIL)
    decisions = every_period_decisions(make_plant(model, sail, flywheel), open_loop(angle_rad),
                                       period_s, SAIL)
    skipped = 0
    for k, (decision, horizon) in enumerate(decisions):
        for later, _ in decisions[k + 1:k + horizon]:
            assert not later.done and later.phase == decision.phase, k
            if model == "paper":
                assert later.pattern == decision.pattern, k
        skipped = max(skipped, horizon - 1)
    assert skipped > 10          # the check saw horizons that skip


@pytest.mark.parametrize("model, flywheel", [("paper", True), ("multibody", False)])
def test_where_the_rate_bound_fails_the_profile_decides_every_period(model, flywheel):
    """The paper's with-flywheel model (the sail's rate follows the hub's tilt, eq 25) and
    the 3-D sail without it (its axis precesses): no horizon."""
    plant = make_plant(model, SAIL, flywheel)
    obs = starting_observation(plant)
    law = plan(open_loop(0.5), obs, SAIL, 1.0, 1e-3, 1e-5, 1e9).law
    assert law.horizon_s(obs, law.decide(obs)) == 0.0


def test_time_to_cover_is_the_root_of_the_motion():
    assert laws.time_to_cover_s(2.0, 0.0, 1.0) == pytest.approx(2.0, rel=1e-15)  # a t^2/2
    assert laws.time_to_cover_s(3.0, 1.0, 1e-300) == pytest.approx(3.0, rel=1e-12)  # r t
    t = laws.time_to_cover_s(0.7, 0.3, 0.2)
    assert 0.3 * t + 0.1 * t * t == pytest.approx(0.7, rel=1e-14)
    assert laws.time_to_cover_s(0.0, 0.3, 0.2) == 0.0
    assert np.isfinite(laws.time_to_cover_s(1e-12, 1e3, 1e-9))


def test_a_schedule_ends_by_the_period_that_ends_the_goal():
    """schedule_periods: at most max_schedule_s, and no period past the allowance."""
    from sail_controller.core.schedule import schedule_periods

    class Law:
        def horizon_s(self, obs, decision):
            return 95.0
    T = 10 ** 9
    assert schedule_periods(Law(), None, None, T, 1000.0, 0, 10 ** 12) == 95
    assert schedule_periods(Law(), None, None, T, 30.0, 0, 10 ** 12) == 30
    assert schedule_periods(Law(), None, None, T, 1000.0, 990 * T, 1000 * T) == 10
    assert schedule_periods(Law(), None, None, T, 0.0, 0, 10 ** 12) == 1
    assert schedule_periods(object(), None, None, T, 1000.0, 0, 10 ** 12) == 1


def test_the_supervisor_commands_schedules_and_feeds_back_on_the_telemetry_between():
    """Table 1's 0.5 rad turn through the supervisor: the goal ends in the every-period
    loop's period (reference: fly_goal every period), with feedback on the telemetry
    states between the schedules' ends."""
    commands, feedback = supervised(open_loop(0.5), "paper", False, 0.1)
    every = fly_goal(make_plant("paper", SAIL, False), open_loop(0.5), 0.1)
    assert commands[-1].stamp_ns == round(every.time_s * 1e9)
    assert len(commands) < 40 and len(feedback) > len(commands)
    remaining = [f.remaining_error_rad for f in feedback]
    assert remaining == sorted(remaining, reverse=True) and remaining[-1] < 0.05


def test_a_schedule_is_sent_again_only_to_a_plant_stepping_it_by_its_hold_policy():
    """Table 1's profile commanded as one schedule. A plant that has it steps on and
    publishes a state only every schedule_state_period_s (10 s here): those states get
    no command (before: each got the schedule again, 257 copies in the demo's turn,
    each a publish and, at the plant's next rendezvous, a take). A plant that lost it
    waits at each period, its hold policy stepping one at a time, and publishes a state
    a period after the last one: that state gets the schedule again, and so does the
    next if that copy was lost too."""
    s = 10**9
    sup = GoalSupervisor(SAIL, SupervisorSettings(control_period_s=1.0, feedback_every=1,
                                                  max_schedule_s=MAX_SCHEDULE_S))
    sup.on_books_session("")
    sup.on_plant_description("run", 1.0, SAIL, SAIL, [], True, MAX_SCHEDULE_S)
    plant = make_plant("paper", SAIL, False)
    obs = plant.observe(plant.initial_state(), 0.0, plant.film_shape(
        plant.initial_state(), ReflectivityPattern.uniform(SAIL.reflectivity_high))[1])
    sup.start_goal("a", open_loop(0.5), 0)
    first, = sup.on_state(0, obs, 0).commands
    assert first.next_ns > 30 * s
    # The plant has it: telemetry at 10, 20, 30 s.
    assert [sup.on_state(t * s, obs, t * s).commands for t in (10, 20, 30)] == [[]] * 3
    # Lost: the hold policy's states at 31, 32 s (a period after the last heard) get it.
    assert [sup.on_state(t * s, obs, t * s).commands for t in (31, 32)] == [[first]] * 2


def test_a_goal_that_supersedes_one_inside_its_schedule_starts_at_the_schedules_end():
    """Table 1's profile commanded as one schedule, superseded by a second goal at a
    telemetry state inside it: the plant is stepping that schedule without waiting and
    reports its periods as one interval, so the new goal is planned at the schedule's
    end (the state the plant waits on), and the old goal's energy is that interval's
    (reference: the one energy report of the schedule, eq (21) over its periods). Before,
    the new goal commanded at the telemetry state (a stamp the plant had stepped past),
    and the old goal's window ended a period after its last decision, inside the
    interval, which the books cannot split: its energy came back NaN."""
    s = 10**9
    sup = GoalSupervisor(SAIL, SupervisorSettings(control_period_s=1.0, feedback_every=1,
                                                  max_schedule_s=MAX_SCHEDULE_S,
                                                  energy_wait_s=1.0))
    sup.on_books_session("")
    sup.on_plant_description("run", 1.0, SAIL, SAIL, [], True, MAX_SCHEDULE_S)
    plant = make_plant("paper", SAIL, False)
    state = plant.initial_state()
    safe = ReflectivityPattern.uniform(SAIL.reflectivity_high)

    def observe(t_s):
        return plant.observe(state, float(t_s), plant.film_shape(state, safe)[1])

    sup.start_goal("a", open_loop(0.5), 0)
    first, = sup.on_state(0, observe(0), 0).commands
    end_ns = first.next_ns
    assert end_ns > 20 * s                                  # one schedule, > 20 periods
    for _ in range(10):
        state, area_m2 = plant.step(state, first.pattern, 1.0)
    assert sup.start_goal("b", open_loop(0.05), 10 * s) == Actions()
    inside = sup.on_state(10 * s, observe(10), 10 * s)
    assert inside.commands == []                 # telemetry of a plant that steps it
    for _ in range(end_ns // s - 10):
        state, area_m2 = plant.step(state, first.pattern, 1.0)
    energy_j = SAIL.switching_power_w_m2 * area_m2 * end_ns / s
    (key, result), = sup.on_energy(end_ns, energy_j, energy_j / (end_ns / s), 10 * s,
                                   plant_run="run", period_ns=end_ns).results
    assert key == "a" and result.error_code == ErrorCode.ABORTED
    assert result.energy_j == pytest.approx(energy_j, rel=1e-15)
    at_end = sup.on_state(end_ns, observe(end_ns / s), 12 * s)
    assert [c.stamp_ns for c in at_end.commands] == [end_ns]   # goal b's first command


def test_a_realtime_plant_is_commanded_every_period():
    """A plant that announces a mode other than lockstep steps on without waiting: a
    schedule saves nothing there (test_realtime_at_speed: with the closed loop's, 111
    commands came too late at 100x and were refused). Table 1's profile, which a lockstep
    plant is commanded in one schedule, is commanded a period at a time."""
    plant = make_plant("paper", SAIL, False)
    obs = plant.observe(plant.initial_state(), 0.0, plant.film_shape(
        plant.initial_state(), ReflectivityPattern.uniform(SAIL.reflectivity_high))[1])
    first = {}
    for lockstep in (True, False):
        sup = GoalSupervisor(SAIL, SupervisorSettings(control_period_s=1.0,
                                                      max_schedule_s=MAX_SCHEDULE_S))
        sup.on_books_session("")
        sup.on_plant_description("run", 1.0, SAIL, SAIL, [], True, MAX_SCHEDULE_S, lockstep)
        sup.start_goal("g", open_loop(0.5), 0)
        first[lockstep], = sup.on_state(0, obs, 0).commands
    assert first[True].next_ns > 20 * 10**9 and first[False].next_ns == 0
