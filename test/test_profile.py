"""Graph tier: ``./sail profile``'s figures (docs/performance.md) are what the run did.

The references: a lockstep turn steps, applies and books every control period once,
plus the idle command after the goal (so the applied and energy counts per period are
1 within two messages in the turn's periods); states and commands come at least once a
period (a lockstep plant that waits publishes its state again, and the controller
answers it again); CPU time is real and bounded by the cores (the
processes together cannot use more than the machine's cores over the turn's wall time,
give or take one clock tick per process)."""

import os

from sail_bringup.graph_profile import profile
from sail_bringup.launch import THIS_PROCESS
from sail_bringup.scenario import scenario_from_mapping

TURN = {
    "name": "profiled_turn", "model": "paper", "with_flywheel": False,
    "control_period_s": 1.0,
    "goal": {"target": "turn_angle", "turn_angle_rad": 0.5, "strategy": "closed_loop",
             "sector_angle_rad": "pi"},
    "controller": {"max_schedule_s": 0.0},       # the every-period rendezvous profiled
}
TICK_S = 1.0 / os.sysconf("SC_CLK_TCK")   # /proc's CPU time resolution


def test_the_profile_counts_every_period_and_no_more_cpu_than_the_cores_have(tmp_path):
    p = profile(scenario_from_mapping(TURN), tmp_path)
    n = p["periods"]
    assert n > 100
    for topic in ("/reflectivity_applied", "/energy"):
        assert abs(p["messages_per_period"][topic] * n - n) <= 2, (topic, p)
    for topic in ("/sail_state", "/reflectivity_cmd"):
        assert p["messages_per_period"][topic] >= 1.0, (topic, p)
    cpu = p["cpu_ms_per_period"]
    assert set(cpu) >= {"plant", "controller", "power_monitor", "recorder", THIS_PROCESS}, cpu
    assert all(ms > 0.0 for ms in cpu.values()), cpu
    total_s = sum(cpu.values()) * n / 1e3
    assert total_s <= os.cpu_count() * p["turn_wall_time_s"] + len(cpu) * TICK_S, p
    assert abs(p["wall_ms_per_period"] * n / 1e3 - p["turn_wall_time_s"]) < 1e-9
