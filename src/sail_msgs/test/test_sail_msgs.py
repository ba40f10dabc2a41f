"""Message tier: the generated interfaces import, carry their fields, serialise, and
every field documents its unit, frame or range."""

from pathlib import Path

from rclpy.serialization import deserialize_message, serialize_message

from sail_msgs.msg import SailState

INTERFACE_DIR = Path(__file__).resolve().parents[1]


def test_sail_state_round_trips_through_cdr():
    msg = SailState()
    msg.model = "paper"
    msg.spin_rate_rad_s = 1.0
    msg.sun_angle_rad = 0.1
    msg.q_despun_to_inertial.w = 1.0
    msg.momentum_total_n_m_s.z = 20000.0
    back = deserialize_message(serialize_message(msg), SailState)
    assert back.model == "paper"
    # CDR carries float64 exactly: the reference is the value we wrote.
    assert back.spin_rate_rad_s == 1.0
    assert back.sun_angle_rad == 0.1
    assert back.q_despun_to_inertial.w == 1.0
    assert back.momentum_total_n_m_s.z == 20000.0


def _field_lines(path: Path):
    for raw in path.read_text(encoding="utf-8").splitlines():
        line = raw.strip()
        if line and not line.startswith("#") and line != "---":
            yield raw


def test_every_field_is_documented():
    files = sorted(INTERFACE_DIR.glob("msg/*.msg")) + sorted(INTERFACE_DIR.glob("action/*.action"))
    assert files, "no interface files found"
    undocumented = [f"{p.name}: {line.strip()}" for p in files for line in _field_lines(p)
                    if "#" not in line]
    assert undocumented == []
