"""SailParameters: ranges, types, cross-checks, YAML loading and --set parsing.

Reference values are the paper's (Makarenkova; docs/paper-digest.md) and the ranges
declared in params.py's field metadata.
"""

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sail_core.params import ParameterError, SailParameters, parse_assignment

SPECS = SailParameters.specs()
# Fields whose closed bounds collide with a cross-check at the paper's other values.
_CROSS_LIMITED = {"hub_radius_m", "film_radius_m", "reflectivity_high", "reflectivity_low",
                  "inertia_spin_kg_m2", "inertia_transverse_kg_m2", "sail_inertia_kg_m2"}


def test_defaults_are_the_papers():
    p = SailParameters()
    # Paper, text after eq (6), after eq (21) and before Table 2.
    paper = dict(solar_flux_w_m2=1353.0, film_radius_m=25.0, hub_radius_m=5.0,
                 film_areal_density_kg_m2=7e-3, poisson_ratio=0.3, spin_rate_rad_s=1.0,
                 reflectivity_high=0.8, reflectivity_low=0.1, sector_angle_rad=math.pi,
                 initial_sun_angle_rad=0.1, turn_axis_angle_rad=0.2,
                 inertia_spin_kg_m2=20000.0, inertia_transverse_kg_m2=10000.0,
                 switching_power_w_m2=7.0, turn_angle_rad=1.0, sail_inertia_kg_m2=40000.0,
                 max_sail_rate_rad_s=3.5e-3)
    for name, value in paper.items():
        assert_allclose(getattr(p, name), value, rtol=0, atol=0)


def test_every_parameter_has_a_range_and_a_unit():
    for spec in SPECS:
        assert spec.unit and spec.description, spec.name
        assert spec.lo is not None or spec.hi is not None, spec.name


@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.name)
def test_out_of_range_is_refused_naming_key_value_and_range(spec):
    # Probe on an open bound and just past a closed one (ranges: params.py metadata).
    # Every field is range-checked before the cross-checks, so the field itself is named.
    for bound, is_open, sign in ((spec.lo, spec.lo_open, -1), (spec.hi, spec.hi_open, 1)):
        if bound is None:
            continue
        step = 1 if spec.kind == "int" else max(1e-6, 1e-6 * abs(bound))
        bad = bound if is_open else bound + sign * step
        with pytest.raises(ParameterError) as info:
            SailParameters().replace(**{spec.name: bad})
        msg = str(info.value)
        assert info.value.key == spec.name
        assert spec.name in msg and repr(bad) in msg and spec.allowed() in msg
        # The bound itself is accepted when closed.
        if not is_open and spec.name not in _CROSS_LIMITED:
            accepted = SailParameters().replace(**{spec.name: bound})
            assert_allclose(getattr(accepted, spec.name), bound, rtol=0)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.name)
def test_non_finite_is_refused(spec, bad):
    with pytest.raises(ParameterError) as info:
        SailParameters().replace(**{spec.name: bad})
    assert info.value.key == spec.name
    assert spec.name in str(info.value)


@pytest.mark.parametrize("bad", ["1.0", None, True, [1.0], {"a": 1}])
@pytest.mark.parametrize("spec", SPECS, ids=lambda s: s.name)
def test_wrong_type_is_refused(spec, bad):
    with pytest.raises(ParameterError) as info:
        SailParameters().replace(**{spec.name: bad})
    assert info.value.key == spec.name


def test_integer_fields_refuse_fractions_and_accept_whole_floats():
    with pytest.raises(ParameterError, match="panel_count"):
        SailParameters(panel_count=7.5)
    p = SailParameters(panel_count=36.0, ring_count=4)
    assert p.panel_count == 36 and isinstance(p.panel_count, int)


def test_unknown_key_is_refused_with_the_known_names():
    with pytest.raises(ParameterError) as info:
        SailParameters.from_mapping({"film_radius": 25.0})
    assert info.value.key == "film_radius"
    assert "film_radius_m" in str(info.value)


def test_non_mapping_is_refused():
    with pytest.raises(ParameterError, match="mapping"):
        SailParameters.from_mapping([("film_radius_m", 25.0)])


@pytest.mark.parametrize("values,key", [
    (dict(hub_radius_m=25.0), "hub_radius_m"),              # R_h < R_f
    (dict(reflectivity_low=0.8), "reflectivity_low"),       # N2 < N1
    (dict(sail_inertia_kg_m2=9999.0), "sail_inertia_kg_m2"),  # I_sail >= I_x
    (dict(inertia_spin_kg_m2=20001.0, inertia_transverse_kg_m2=10000.0),
     "inertia_spin_kg_m2"),                                 # I_z <= 2 I_x
])
def test_cross_checks(values, key):
    with pytest.raises(ParameterError) as info:
        SailParameters().replace(**values)
    assert info.value.key == key
    assert key in str(info.value) and "allowed" in str(info.value)


def test_cross_check_boundary_of_flat_plate_is_allowed():
    # I_z = 2 I_x exactly is a flat plate (perpendicular-axis theorem).
    p = SailParameters(inertia_spin_kg_m2=20000.0, inertia_transverse_kg_m2=10000.0)
    assert_allclose(p.inertia_spin_kg_m2, 2 * p.inertia_transverse_kg_m2, rtol=0)


def test_yaml_loading_flat_and_nested(tmp_path):
    flat = tmp_path / "flat.yaml"
    flat.write_text("sector_angle_rad: 0.7853981633974483\nturn_angle_rad: 0.5\n")
    nested = tmp_path / "nested.yaml"
    nested.write_text("parameters:\n  film_radius_m: 30.0\n")
    p = SailParameters.from_yaml(flat)
    assert_allclose([p.sector_angle_rad, p.turn_angle_rad], [math.pi / 4, 0.5], rtol=1e-15)
    assert_allclose(SailParameters.from_yaml(nested).film_radius_m, 30.0, rtol=0)
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert SailParameters.from_yaml(empty) == SailParameters()


def test_yaml_errors_name_the_key_and_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("poisson_ratio: 0.7\n")
    with pytest.raises(ParameterError) as info:
        SailParameters.from_yaml(bad)
    assert info.value.key == "poisson_ratio"
    assert "0.7" in str(info.value) and str(bad) in str(info.value)


@pytest.mark.parametrize("text,name,value", [
    ("sector_angle_rad=pi/4", "sector_angle_rad", math.pi / 4),
    ("sector_angle_rad = 2*pi", "sector_angle_rad", 2 * math.pi),
    ("sector_angle_rad=0.5pi", "sector_angle_rad", 0.5 * math.pi),
    ("turn_angle_rad=-pi", "turn_angle_rad", -math.pi),
    ("film_radius_m=30", "film_radius_m", 30.0),
    ("max_sail_rate_rad_s=3.5e-3", "max_sail_rate_rad_s", 3.5e-3),
])
def test_parse_assignment(text, name, value):
    got_name, got_value = parse_assignment(text)
    assert got_name == name
    assert_allclose(got_value, value, rtol=1e-15)


@pytest.mark.parametrize("text,key", [("film_radius_m", "film_radius_m"),
                                      ("=3", "=3"), ("film_radius_m=abc", "film_radius_m")])
def test_parse_assignment_errors(text, key):
    with pytest.raises(ParameterError) as info:
        parse_assignment(text)
    assert info.value.key == key


def test_replace_keeps_validation_and_immutability():
    p = SailParameters()
    q = p.replace(sector_angle_rad=math.pi / 2)
    assert_allclose([p.sector_angle_rad, q.sector_angle_rad], [math.pi, math.pi / 2], rtol=0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.sector_angle_rad = 1.0


def test_replace_checks_only_the_fields_given_and_equals_a_full_construction():
    """replace() checks the fields it is given and the cross checks, and takes the
    others from its (checked, immutable) base. Reference: the full construction that
    dataclasses.replace makes (every field checked again): the same set, field types
    included (an integer for a float field becomes a float), and the same refusals."""
    rng = np.random.default_rng(5)
    base = SailParameters(film_radius_m=30.0)
    for _ in range(200):
        spec = SPECS[rng.integers(len(SPECS))]
        lo = spec.lo if spec.lo is not None else -1e3
        hi = spec.hi if spec.hi is not None else 1e3
        value = float(rng.uniform(lo, hi)) if spec.kind != "int" else int(rng.integers(
            max(lo, 1), min(hi, 100) + 1))
        try:
            want = dataclasses.replace(base, **{spec.name: value})
        except ParameterError as exc:
            with pytest.raises(ParameterError) as info:
                base.replace(**{spec.name: value})
            assert (info.value.key, str(info.value)) == (exc.key, str(exc))
            continue
        got = base.replace(**{spec.name: value})
        assert got == want and [type(v) for v in got.to_dict().values()] == \
            [type(v) for v in want.to_dict().values()]
    assert type(base.replace(film_radius_m=40).film_radius_m) is float


def test_to_dict_round_trip():
    p = SailParameters(film_radius_m=30.0)
    assert SailParameters.from_mapping(p.to_dict()) == p
    assert list(p.to_dict()) == [s.name for s in SPECS]


def test_random_valid_sets_construct():
    # Seeded sample of valid values inside every range: construction must accept them.
    rng = np.random.default_rng(3)
    for _ in range(50):
        rf = rng.uniform(5.0, 100.0)
        ix = rng.uniform(1e3, 1e5)
        p = SailParameters(film_radius_m=rf, hub_radius_m=rng.uniform(0.05, 0.9) * rf,
                           inertia_transverse_kg_m2=ix,
                           inertia_spin_kg_m2=rng.uniform(0.1, 2.0) * ix,
                           sail_inertia_kg_m2=ix * rng.uniform(1.0, 5.0),
                           reflectivity_high=rng.uniform(0.5, 1.0),
                           reflectivity_low=rng.uniform(0.0, 0.49))
        assert p.hub_radius_m < p.film_radius_m
