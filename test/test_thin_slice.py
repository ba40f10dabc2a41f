"""The first slice through every layer: the plant node runs as its own process and a
SailState reaches a subscriber over DDS. With no controller, a realtime plant holds
the uniform (safe) film, so the sail stays at rest in its spin."""

import math

from rosgraph_msgs.msg import Clock

from graph_helpers import spin_until
from sail_bringup.launch import NodeSpec
from sail_core.params import SailParameters
from sail_msgs.msg import SailState


def test_plant_publishes_sail_state_over_dds(probe, launch):
    received, clocks = [], []
    probe.create_subscription(SailState, "/sail_state", received.append, 10)
    probe.create_subscription(Clock, "/clock", clocks.append, 10)
    launch(NodeSpec("sail_dynamics", "plant", "plant",
                    parameters={"initial_sun_angle_rad": 0.25, "mode": "realtime",
                                "control_period_s": 0.02}),
           probe_node=probe)

    assert spin_until(probe, lambda: len(received) >= 3 and len(clocks) >= 3, timeout_s=15.0)
    msg = received[-1]
    p = SailParameters()
    assert msg.model == "paper"
    # The parameter given on the command line arrives: the sun angle is theta0
    # (eq. 12 at theta1 = 0; acos(cos(x)) to rounding).
    assert math.isclose(msg.sun_angle_rad, 0.25, abs_tol=1e-12)
    # Analytic: |L| = I_z * omega_s for the sail at rest in its spin (1e-12 relative).
    # Reference for theta0 = 0.25 rad: the quaternion below.
    m = msg.momentum_total_n_m_s
    assert math.isclose(math.sqrt(m.x**2 + m.y**2 + m.z**2),
                        p.inertia_spin_kg_m2 * p.spin_rate_rad_s, rel_tol=1e-12)
    # The spin axis z_N is x_I-rotated by theta0 (eq. 8): z = (0, -sin theta0, cos theta0).
    q = msg.q_despun_to_inertial
    z = (2 * (q.x * q.z + q.y * q.w), 2 * (q.y * q.z - q.x * q.w), 1 - 2 * (q.x**2 + q.y**2))
    assert math.isclose(z[1], -math.sin(0.25), abs_tol=1e-12)
    assert math.isclose(z[2], math.cos(0.25), abs_tol=1e-12)
    # Simulated time advances by control_period_s per state (20 ms, exact in ns).
    t = [c.clock.sec * 10**9 + c.clock.nanosec for c in clocks]
    assert all(b - a == 20_000_000 for a, b in zip(t, t[1:]))


def test_plant_refuses_invalid_parameter(launch, tmp_path):
    """A parameter out of range stops the node with a message naming it."""
    import subprocess

    spec = NodeSpec("sail_dynamics", "plant", "plant", parameters={"reflectivity_low": 1.5})
    done = subprocess.run(spec.command(), capture_output=True, text=True, timeout=30)
    assert done.returncode != 0
    assert "reflectivity_low" in done.stderr and "1.5" in done.stderr


def test_a_node_given_an_unknown_executor_says_so_and_exits_2():
    """``SAIL_EXECUTOR`` picks every node's executor (``events`` by default, ``single``);
    a typo is one line naming the variable and the choices, exit 2, not a traceback."""
    import os
    import subprocess

    spec = NodeSpec("sail_dynamics", "plant", "plant")
    done = subprocess.run(spec.command(), capture_output=True, text=True, timeout=30,
                          env={**os.environ, "SAIL_EXECUTOR": "event"})
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip().splitlines() == [
        "plant: SAIL_EXECUTOR = 'event': must be one of events, single"]
