"""The constellation scenario (issue 11, "Done when"): three sails in one domain, one plant
hosting them, each sail's controller and power monitor in its namespace. Each sail's
turn must equal its run alone bit for bit: in lockstep the same commands on the same
states give the same numbers (determinism, not a tolerance)."""

import pytest

from graph_helpers import assert_every_status_ok
from sail_bringup.paths import find_scenario
from sail_bringup.run_scenario import Progress, run
from sail_bringup.scenario import load_scenario

pytestmark = pytest.mark.graph

FIELDS = ("error_code", "turn_time_s", "energy_j", "final_error_rad", "final_rate_rad_s",
          "sector_angle_rad")


def test_each_sail_of_the_constellation_turns_as_it_does_alone(tmp_path):
    sc = load_scenario(find_scenario("constellation"))
    assert list(sc.sails) == ["sail_a", "sail_b", "sail_c"]
    together = run(sc, tmp_path / "constellation", Progress(False))
    assert together["error_code"] == 0, together["error"]
    assert_every_status_ok(together)               # nine statuses, all OK after the goals
    assert len(together["diagnostics"]) >= 9
    turns = together["sails"]
    assert len({turns[ns]["turn_time_s"] for ns in turns}) == 3          # three turns
    for ns, sail in sc.sails.items():
        alone = run(sail, tmp_path / ns, Progress(False))
        for field in FIELDS:
            assert turns[ns][field] == alone[field], (ns, field, turns[ns][field], alone[field])
