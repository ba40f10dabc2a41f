"""The one parameter set of the sail: every parameter the paper names, plus our own.

Values are SI. Defaults are the paper's (Makarenkova, "Attitude control of a solar
sail"; see docs/paper-digest in the project's shared docs). The same names are used by
YAML files, ROS parameters, the ``--set NAME=VALUE`` option of the CLI and the docs.

Each field carries its unit, description and allowed range in its ``metadata``; that
metadata is the single source of truth for validation, for the ROS parameter
descriptors the nodes declare, and for the generated parameter table in the docs.

Paper symbol -> our name
------------------------
S -> solar_flux_w_m2, R_f -> film_radius_m, R_h -> hub_radius_m,
sigma -> film_areal_density_kg_m2, mu -> poisson_ratio, omega_s -> spin_rate_rad_s,
N1 -> reflectivity_high, N2 -> reflectivity_low, lambda -> sector_angle_rad,
theta0 -> initial_sun_angle_rad, alpha -> turn_axis_angle_rad,
I_z -> inertia_spin_kg_m2, I_x -> inertia_transverse_kg_m2,
w_s -> switching_power_w_m2, (1 rad turn) -> turn_angle_rad,
I_sail -> sail_inertia_kg_m2, omega_sail limit -> max_sail_rate_rad_s.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from .safe_yaml import brief, load_yaml_file
from .units import TWO_PI


class ParameterError(ValueError):
    """A parameter was unknown, of the wrong type, or out of its allowed range.

    The message always names the key, the value given and what is allowed.
    """

    def __init__(self, key: str, value: Any, allowed: str):
        self.key = key
        self.value = value
        self.allowed = allowed
        super().__init__(f"parameter {brief(str(key))} = {brief(value)} is invalid: "
                         f"allowed {allowed}")


def _p(default, unit: str, description: str, *, lo=None, hi=None,
       lo_open=False, hi_open=False, kind: str = "float", choices=None):
    """Declare one parameter: its default, unit, description and allowed range."""
    return field(default=default, metadata=dict(
        unit=unit, description=description, lo=lo, hi=hi, lo_open=lo_open,
        hi_open=hi_open, kind=kind, choices=choices))


@dataclass(frozen=True)
class SailParameters:
    """Every parameter of the sail, its environment and its models (SI units).

    Instances are immutable and always valid: construction validates every value
    and the cross-checks between values. Use :meth:`replace` to derive a new set.
    """

    # --- Environment and film (paper, eqs 1-6) -----------------------------------
    solar_flux_w_m2: float = _p(
        1353.0, "W/m^2", "Solar energy flux density S at the sail (paper: 1353).",
        lo=0.0, lo_open=True, hi=1.0e6)
    film_radius_m: float = _p(
        25.0, "m", "Outer radius R_f of the circular film (paper: 25).",
        lo=0.0, lo_open=True, hi=1.0e4)
    hub_radius_m: float = _p(
        5.0, "m", "Radius R_h of the rigid cylindrical hub that holds the film (paper: 5). "
        "Must be less than film_radius_m.", lo=0.0, lo_open=True, hi=1.0e4)
    film_areal_density_kg_m2: float = _p(
        7.0e-3, "kg/m^2", "Areal density sigma of the film (paper: 7e-3).",
        lo=0.0, lo_open=True, hi=10.0)
    poisson_ratio: float = _p(
        0.3, "1", "Poisson ratio mu of the film material (paper: 0.3).",
        lo=-1.0, lo_open=True, hi=0.5)
    spin_rate_rad_s: float = _p(
        1.0, "rad/s", "Initial spin rate omega_s of hub + film about body z (paper: 1).",
        lo=0.0, lo_open=True, hi=100.0)
    reflectivity_high: float = _p(
        0.8, "1", "Reflectivity N1 of the film in its reflective state (paper: 0.8).",
        lo=0.0, hi=1.0)
    reflectivity_low: float = _p(
        0.1, "1", "Reflectivity N2 of a switched sector (paper: 0.1). "
        "Must be less than reflectivity_high.", lo=0.0, hi=1.0)
    sector_angle_rad: float = _p(
        math.pi, "rad", "Total angle lambda of the film sector whose reflectivity is "
        "switched (paper: pi, pi/2, pi/4).", lo=0.0, lo_open=True, hi=TWO_PI)

    # --- Turn without flywheel (eqs 7-21, Table 1) --------------------------------
    initial_sun_angle_rad: float = _p(
        0.1, "rad", "Sun incidence angle theta0 before the turn: angle between the sun "
        "line and the sail normal (paper: 0.1).", lo=0.0, hi=math.pi / 2, hi_open=True)
    turn_axis_angle_rad: float = _p(
        0.2, "rad", "Angle alpha between the turn axis OM and the X1 axis, eq (9) "
        "(paper: 0.2).", lo=-math.pi, lo_open=True, hi=math.pi)
    inertia_spin_kg_m2: float = _p(
        20000.0, "kg*m^2", "Moment of inertia I_z of hub + film about the spin axis "
        "(paper: 20000).", lo=0.0, lo_open=True, hi=1.0e12)
    inertia_transverse_kg_m2: float = _p(
        10000.0, "kg*m^2", "Moment of inertia I_x of hub + film about a transverse "
        "(turn) axis (paper: 10000).", lo=0.0, lo_open=True, hi=1.0e12)
    switching_power_w_m2: float = _p(
        7.0, "W/m^2", "Electric power w_s that holds 1 m^2 of film in its switched "
        "state, eq (21) (paper: 7).", lo=0.0, hi=1.0e4)
    turn_angle_rad: float = _p(
        1.0, "rad", "Angle of the commanded turn (paper: 1).",
        lo=0.0, lo_open=True, hi=math.pi)

    # --- Turn with the compensating flywheel (eqs 22-40, Table 2) -----------------
    sail_inertia_kg_m2: float = _p(
        40000.0, "kg*m^2", "Moment of inertia I_sail of the whole sail (hub + film + "
        "flywheel) about the total-momentum axis, eq (40) (paper: 40000). Must be at "
        "least inertia_transverse_kg_m2.", lo=0.0, lo_open=True, hi=1.0e12)
    max_sail_rate_rad_s: float = _p(
        3.5e-3, "rad/s", "Limit on the sail's turn rate omega_sail about the total "
        "momentum, eq (25), that keeps the film deflection (29) small (paper: 3.5e-3).",
        lo=0.0, lo_open=True, hi=10.0)

    # --- Our own: the 3-D model --------------------------------------------------
    flywheel_momentum_ratio: float = _p(
        1.0, "1", "Flywheel spin momentum as a fraction of the hub + film spin "
        "momentum, opposite in sign: 1 cancels it (the paper's design), 0 is a "
        "flywheel at rest. Used only in the with-flywheel configuration.",
        lo=0.0, hi=10.0)
    flywheel_inertia_spin_kg_m2: float = _p(
        2000.0, "kg*m^2", "Moment of inertia of the flywheel about its spin axis (our "
        "choice; it only sets how fast the flywheel turns).",
        lo=0.0, lo_open=True, hi=1.0e12)
    panel_count: int = _p(
        72, "1", "Number of azimuthal panels the film is divided into for solar "
        "radiation pressure and switching.", lo=4, hi=100000, kind="int")
    ring_count: int = _p(
        8, "1", "Number of radial rings the film is divided into.",
        lo=1, hi=10000, kind="int")
    specular_fraction: float = _p(
        1.0, "1", "Fraction s of reflected light that is reflected specularly "
        "(McInnes, Solar Sailing, sec. 2.6). The paper assumes 1.", lo=0.0, hi=1.0)
    front_lambertian_coefficient: float = _p(
        2.0 / 3.0, "1", "Non-Lambertian coefficient B_f of the front (sunlit) side "
        "(McInnes; 2/3 for a Lambertian surface).", lo=0.0, hi=1.0)
    back_lambertian_coefficient: float = _p(
        2.0 / 3.0, "1", "Non-Lambertian coefficient B_b of the back side (McInnes).",
        lo=0.0, hi=1.0)
    front_emissivity: float = _p(
        0.0, "1", "Emissivity eps_f of the front side (McInnes). The paper neglects "
        "re-emission: 0.", lo=0.0, hi=1.0)
    back_emissivity: float = _p(
        0.0, "1", "Emissivity eps_b of the back side (McInnes). The paper neglects "
        "re-emission: 0.", lo=0.0, hi=1.0)
    integration_step_s: float = _p(
        0.05, "s", "Fixed step of the 3-D model's integrator.",
        lo=0.0, lo_open=True, hi=100.0)

    # --------------------------------------------------------------------------
    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, _check_one(f, getattr(self, f.name)))
        self._cross_check()

    def _cross_check(self):
        if not self.hub_radius_m < self.film_radius_m:
            raise ParameterError(
                "hub_radius_m", self.hub_radius_m,
                f"less than film_radius_m = {self.film_radius_m!r}")
        if not self.reflectivity_low < self.reflectivity_high:
            raise ParameterError(
                "reflectivity_low", self.reflectivity_low,
                f"less than reflectivity_high = {self.reflectivity_high!r}")
        if not self.inertia_transverse_kg_m2 <= self.sail_inertia_kg_m2:
            raise ParameterError(
                "sail_inertia_kg_m2", self.sail_inertia_kg_m2,
                f"at least inertia_transverse_kg_m2 = {self.inertia_transverse_kg_m2!r}")
        # A rigid axisymmetric body obeys the triangle inequality of inertia:
        # I_z <= 2 I_x (equality for a flat plate).
        if not self.inertia_spin_kg_m2 <= 2.0 * self.inertia_transverse_kg_m2 * (1 + 1e-12):
            raise ParameterError(
                "inertia_spin_kg_m2", self.inertia_spin_kg_m2,
                "at most 2 * inertia_transverse_kg_m2 = "
                f"{2.0 * self.inertia_transverse_kg_m2!r} (triangle inequality of a "
                "rigid body's principal inertias)")

    # --------------------------------------------------------------------------
    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], base: "SailParameters | None" = None
                     ) -> "SailParameters":
        """Build a set from ``values`` over ``base`` (default: the paper's values).

        Raises
        ------
        ParameterError
            For an unknown key, a value of the wrong type or out of range.
        """
        if not isinstance(values, Mapping):
            raise ParameterError("<parameters>", values, "a mapping of name: value")
        known = {f.name for f in dataclasses.fields(cls)}
        for key in values:
            if key not in known:
                raise ParameterError(str(key), values[key],
                                     "only known parameter names: " + ", ".join(sorted(known)))
        base = base if base is not None else cls()
        # What dataclasses.replace would give (every field checked, then the cross
        # checks), checking only the fields given: the others are the base's, checked
        # when it was made and immutable since (~50 us less a set: the plant's film shape
        # makes two at each telemetry state).
        new = copy.copy(base)
        for f in dataclasses.fields(new):
            if f.name in values:
                object.__setattr__(new, f.name, _check_one(f, values[f.name]))
        new._cross_check()
        return new

    def replace(self, **values: Any) -> "SailParameters":
        """A new validated set with ``values`` changed."""
        return self.from_mapping(values, base=self)

    @classmethod
    def from_yaml(cls, path: "str | Path", base: "SailParameters | None" = None
                  ) -> "SailParameters":
        """Load a set from a YAML file holding ``name: value`` pairs.

        The file may also hold them under a top-level ``parameters:`` key. A file that
        cannot be read as YAML raises :class:`sail_core.safe_yaml.YamlFileError`.
        """
        data = load_yaml_file(Path(path)) or {}
        if isinstance(data, Mapping) and set(data) == {"parameters"}:
            data = data["parameters"] or {}
        try:
            return cls.from_mapping(data, base=base)
        except ParameterError as exc:
            raise ParameterError(exc.key, exc.value, f"{exc.allowed} (in {path})") from None

    def to_dict(self) -> dict:
        """``name: value`` for every parameter, in declaration order."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @classmethod
    def specs(cls) -> "list[ParameterSpec]":
        """Unit, description, range and default of every parameter."""
        return [ParameterSpec.of(f) for f in dataclasses.fields(cls)]


@dataclass(frozen=True)
class ParameterSpec:
    """What one parameter is and what it allows; read from the field metadata."""

    name: str
    default: Any
    unit: str
    description: str
    kind: str
    lo: "float | None"
    hi: "float | None"
    lo_open: bool
    hi_open: bool

    @classmethod
    def of(cls, f: dataclasses.Field) -> "ParameterSpec":
        m = f.metadata
        return cls(f.name, f.default, m["unit"], m["description"], m["kind"],
                   m["lo"], m["hi"], m["lo_open"], m["hi_open"])

    def allowed(self) -> str:
        """The allowed range as text, e.g. ``a number in (0, 10000] m``."""
        what = "an integer" if self.kind == "int" else "a finite number"
        lo = "-inf" if self.lo is None else repr(self.lo)
        hi = "inf" if self.hi is None else repr(self.hi)
        unit = "" if self.unit == "1" else f" {self.unit}"
        return (f"{what} in {'(' if self.lo_open else '['}{lo}, {hi}"
                f"{')' if self.hi_open else ']'}{unit}")


@functools.lru_cache(maxsize=None)
def _spec_of(f: dataclasses.Field) -> ParameterSpec:
    """A field's spec, made once (a validated set checks every field, and the plant's
    film shape makes a set at every telemetry state: ~40 us of specs a set)."""
    return ParameterSpec.of(f)


def _check_one(f: dataclasses.Field, value: Any):
    spec = _spec_of(f)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        # bool is an int in Python; a flag given for a number is always a mistake.
        raise ParameterError(f.name, value, spec.allowed())
    if spec.kind == "int":
        if isinstance(value, float):
            if not (math.isfinite(value) and value.is_integer()):
                raise ParameterError(f.name, value, spec.allowed())
        value = int(value)
    else:
        try:
            value = float(value)
        except OverflowError:            # an integer past the largest float
            raise ParameterError(f.name, value, spec.allowed()) from None
        if not math.isfinite(value):
            raise ParameterError(f.name, value, spec.allowed())
    if spec.lo is not None and (value < spec.lo or (spec.lo_open and value == spec.lo)):
        raise ParameterError(f.name, value, spec.allowed())
    if spec.hi is not None and (value > spec.hi or (spec.hi_open and value == spec.hi)):
        raise ParameterError(f.name, value, spec.allowed())
    return value


def parse_assignment(text: str) -> "tuple[str, float]":
    """Parse a ``NAME=VALUE`` command-line override into ``(name, number)``."""
    name, sep, raw = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise ParameterError(text, text, "the form NAME=VALUE")
    try:
        value = parse_number(raw.strip())
    except ValueError:
        raise ParameterError(name, raw,
                             "a number, or an expression of pi such as pi/4") from None
    return name, value


def parse_number(raw: str) -> float:
    """A float, or a simple multiple/fraction of pi: ``pi``, ``pi/4``, ``2*pi``, ``0.5pi``.

    Raises ValueError for anything else, a division by zero (``pi/0``) included.
    """
    s = raw.replace(" ", "").lower()
    if "pi" not in s:
        return float(s)
    num, slash, den = s.partition("/")
    num = num.replace("*", "").replace("pi", "")
    factor = 1.0 if num in ("", "+") else (-1.0 if num == "-" else float(num))
    divisor = float(den) if slash else 1.0
    if divisor == 0.0:
        raise ValueError(f"{raw!r}: division by zero")
    return factor * math.pi / divisor
