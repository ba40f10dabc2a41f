"""The paper's turn scripts and equations: Tables 1 and 2, analytic limits, conservation
laws, scaling laws, event location, the momentum triangle.

References: PAPER_TABLE1 / PAPER_TABLE2 (the paper's tables, copied once in
paper_cli.py); analytic solutions written out in each test.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sail_core.params import ParameterError, SailParameters
from sail_dynamics.core import integrate, turns
from sail_dynamics.core import momentum_triangle as mt
from sail_dynamics.core import paper_equations as eq
from sail_dynamics.core.film import turning_edge_angle_rad
from sail_tools.paper_cli import PAPER_TABLE1, PAPER_TABLE2

PAPER = SailParameters()
LAMBDAS = [row["sector_angle_rad"] for row in PAPER_TABLE1]


@pytest.fixture(scope="module")
def table1():
    return {lam: turns.turn_without_flywheel(PAPER.replace(sector_angle_rad=lam))
            for lam in LAMBDAS}


@pytest.fixture(scope="module")
def table2():
    return {lam: turns.turn_with_flywheel(PAPER.replace(sector_angle_rad=lam))
            for lam in LAMBDAS}


def quad(f, a, b, n=200):
    x, w = np.polynomial.legendre.leggauss(n)
    t = 0.5 * (b - a) * x + 0.5 * (b + a)
    return 0.5 * (b - a) * np.sum(w * f(t))


def torque_per_inertia(params):
    """a = S (N1 - N2)(R_f^3 - R_h^3) lambda / (3 c I_x), rad/s^2 (eq 7 without cos^3)."""
    return (params.solar_flux_w_m2 * (params.reflectivity_high - params.reflectivity_low)
            * (params.film_radius_m ** 3 - params.hub_radius_m ** 3) * params.sector_angle_rad
            / (3 * 299792458.0 * params.inertia_transverse_kg_m2))


def first_integral(theta1, params):
    """(dtheta1/dt)^2 / 2 from eq (7) with (12): cos(theta) = C cos(theta1 + eps), so
    int_0^theta1 cos^3 = C^3 [s(theta1 + eps) - s(eps)], s(u) = sin u - sin^3 u / 3."""
    t0, al = params.initial_sun_angle_rad, params.turn_axis_angle_rad
    a_, b_ = math.cos(t0), math.sin(t0) * math.cos(al)
    c, eps = math.hypot(a_, b_), math.atan2(b_, a_)

    def s(u):
        return np.sin(u) - np.sin(u) ** 3 / 3
    return torque_per_inertia(params) * c ** 3 * (s(theta1 + eps) - s(eps))


# --- Table 1 ------------------------------------------------------------------------

@pytest.mark.parametrize("row", PAPER_TABLE1, ids=["pi", "pi/2", "pi/4"])
def test_table1_time_and_energy_within_1_percent(table1, row):
    r = table1[row["sector_angle_rad"]]
    assert_allclose(r.turn_time_s, row["turn_time_s"], rtol=0.01)  # paper, Table 1
    assert_allclose(r.energy_j, row["energy_j"], rtol=0.01)        # paper, Table 1


def test_table1_our_numbers(table1):
    # Our reproduction, printed in docs/paper-reproduction.md; the paper's time column
    # (677, 958, 1355 s) agrees to 0.05 %.
    assert_allclose([table1[lam].turn_time_s for lam in LAMBDAS],
                    [677.3017, 957.8493, 1354.6034], rtol=1e-6)


def test_energy_is_power_times_time_exactly(table1):
    for lam, r in table1.items():
        # Eq (21): constant power lambda/2 (R_f^2 - R_h^2) w_s = 7*lam/2*600 W.
        assert_allclose(r.power_w, 7.0 * lam / 2 * 600.0, rtol=1e-15)
        assert_allclose(r.energy_j, r.power_w * r.turn_time_s, rtol=1e-15)
        assert_allclose(r.cumulative_energy_j[-1], r.energy_j, rtol=1e-15)


def test_event_lands_on_the_target_angle():
    rng = np.random.default_rng(11)
    for target in rng.uniform(0.05, 1.5, 6):
        r = turns.turn_without_flywheel(PAPER.replace(turn_angle_rad=float(target)))
        assert abs(r.turned_angle_rad[-1] - target) <= 1e-9          # event location
        assert r.turned_angle_rad[-2] < target                         # first crossing


def test_step_convergence():
    # RK4 truncation error: halving the step changes the turn time by < 1e-9 relative.
    coarse = turns.turn_without_flywheel(PAPER, step_s=integrate.TURN_STEP_S)
    fine = turns.turn_without_flywheel(PAPER, step_s=integrate.TURN_STEP_S / 2)
    assert_allclose(coarse.turn_time_s, fine.turn_time_s, rtol=1e-9)
    assert_allclose(coarse.spin_rate_change_rad_s, fine.spin_rate_change_rad_s, rtol=1e-8)


def test_small_turn_follows_the_constant_torque_parabola():
    # theta0 = 0 and a 1e-4 rad turn: cos^3(theta) = 1 - 1.5e-8 at most, so
    # theta1 = a t^2 / 2 (eq 7 with constant torque) to ~1e-8 relative.
    p = PAPER.replace(initial_sun_angle_rad=0.0, turn_angle_rad=1e-4)
    r = turns.turn_without_flywheel(p, step_s=0.1)
    a = torque_per_inertia(p)
    assert_allclose(r.turn_time_s, math.sqrt(2e-4 / a), rtol=1e-7)
    assert_allclose(r.turned_angle_rad[1:], 0.5 * a * r.time_s[1:] ** 2, rtol=1e-7)


def test_first_integral_of_eq7_holds_along_the_turn(table1):
    # Conservation law: (dtheta1/dt)^2/2 = a int cos^3(theta) dtheta1 (see first_integral).
    for lam, r in table1.items():
        p = PAPER.replace(sector_angle_rad=lam)
        assert_allclose(0.5 * r.turn_rate_rad_s ** 2, first_integral(r.turned_angle_rad, p),
                        rtol=1e-9, atol=1e-18)


def test_turn_time_and_spin_change_by_quadrature(table1):
    # t = int dtheta1 / rate(theta1) and Delta omega_s = int (domega/dt) / rate dtheta1,
    # with rate from the first integral; substitution theta1 = u^2 removes the
    # 1/sqrt singularity at rest. Independent of the integrator.
    p = PAPER
    r = table1[math.pi]

    def rate(th):
        return np.sqrt(2 * first_integral(th, p))

    u_end = math.sqrt(p.turn_angle_rad)
    time = quad(lambda u: 2 * u / rate(u * u), 0.0, u_end)
    u_in = eq.TorqueInput.from_pattern(eq.paper_pattern(p), p)

    def spin_acc(th):
        return np.array([eq.spin_acceleration_rad_s2(t, float(eq.cos_sun_angle(t, p)), u_in, p)
                         for t in th])
    spin = quad(lambda u: 2 * u * spin_acc(u * u) / rate(u * u), 0.0, u_end)
    assert_allclose(r.turn_time_s, time, rtol=1e-8)
    assert_allclose(r.spin_rate_change_rad_s, spin, rtol=1e-7)


def test_spin_rate_change_contradicts_the_papers_column(table1):
    # Eq (20): d omega/dt = lambda * g(theta1) and dt = dtheta1 / (sqrt(lambda) h(theta1)),
    # so Delta omega_s scales as sqrt(lambda) exactly: pi -> pi/4 halves it.
    # The paper's column (1e-4, 1e-5, 1e-6) falls 100x instead.
    d = [table1[lam].spin_rate_change_rad_s for lam in LAMBDAS]
    assert_allclose(d[0] / d[2], 2.0, rtol=1e-9)
    assert_allclose(d[0] / d[1], math.sqrt(2.0), rtol=1e-9)
    # Our values (docs/paper-reproduction.md); beta < 0 by (17), so omega_s decreases.
    assert_allclose(d, [-1.91309e-4, -1.35276e-4, -9.56544e-5], rtol=1e-5)


def test_effective_sector_follows_eq18(table1):
    r = table1[math.pi / 2]
    assert_allclose(r.effective_sector_rad, r.tangential_axis_angle_rad / 2, rtol=1e-15)
    # Eq (17) at theta1 = 0: beta = -atan(cot(alpha)) = -(pi/2 - alpha).
    assert_allclose(r.tangential_axis_angle_rad[0], -(math.pi / 2 - 0.2), rtol=1e-14)
    # Eq (12) at theta1 = 0 gives theta0.
    assert_allclose(r.sun_angle_rad[0], 0.1, rtol=1e-14)


def test_time_falls_and_energy_rises_with_the_sector_angle():
    # Property over random valid parameters (seeded): eq (7) is theta1'' = lambda f(theta1),
    # so T ~ lambda^-1/2 exactly, and W = P T with P ~ lambda, so W ~ lambda^1/2.
    rng = np.random.default_rng(2024)
    for _ in range(8):
        rf = rng.uniform(10.0, 60.0)
        ix = rng.uniform(3e3, 3e4)
        base = PAPER.replace(film_radius_m=rf, hub_radius_m=rng.uniform(0.1, 0.5) * rf,
                             inertia_transverse_kg_m2=ix,
                             inertia_spin_kg_m2=rng.uniform(0.5, 2.0) * ix,
                             sail_inertia_kg_m2=4 * ix,
                             initial_sun_angle_rad=rng.uniform(0.0, 0.5),
                             turn_axis_angle_rad=rng.uniform(-3.0, 3.0),
                             turn_angle_rad=rng.uniform(0.2, 1.2))
        lams = np.sort(rng.uniform(0.1, 2 * math.pi, 3))
        res = [turns.turn_without_flywheel(base.replace(sector_angle_rad=float(lam)))
               for lam in lams]
        times = np.array([r.turn_time_s for r in res])
        energies = np.array([r.energy_j for r in res])
        assert np.all(np.diff(times) < 0) and np.all(np.diff(energies) > 0)
        assert_allclose(times * np.sqrt(lams), times[0] * math.sqrt(lams[0]), rtol=1e-8)


# --- Table 2 ------------------------------------------------------------------------

@pytest.mark.parametrize("row", PAPER_TABLE2, ids=["pi", "pi/2", "pi/4"])
def test_table2_energy_within_5_percent(table2, row):
    assert_allclose(table2[row["sector_angle_rad"]].energy_j, row["energy_j"], rtol=0.05)


@pytest.mark.parametrize("row", PAPER_TABLE2[:2], ids=["pi", "pi/2"])
def test_table2_control_time_within_5_percent(table2, row):
    assert_allclose(table2[row["sector_angle_rad"]].control_time_s, row["control_time_s"],
                    rtol=0.05)  # paper, Table 2


def test_table2_control_time_pi_over_4_is_the_reconstructions():
    # Paper: 200 s. The reconstruction gives 210.8 s (+5.4 %): its sun angle grows while
    # the sail turns during control (cos^3 falls); with cos^3 = 1 it would be 202.9 s.
    # See docs/paper-reproduction.md, "Table 2".
    r = turns.turn_with_flywheel(PAPER.replace(sector_angle_rad=math.pi / 4))
    assert_allclose(r.control_time_s, 210.757, rtol=1e-5)


@pytest.mark.parametrize("row", [PAPER_TABLE2[0], PAPER_TABLE2[2]], ids=["pi", "pi/4"])
def test_table2_total_time_within_10_percent(table2, row):
    assert_allclose(table2[row["sector_angle_rad"]].turn_time_s, row["turn_time_s"],
                    rtol=0.10)  # paper, Table 2


def test_table2_total_time_pi_over_2_is_the_reconstructions(table2):
    # Paper: 400 s. The reconstruction gives 358.2 s (-10.5 %). The free turn at the
    # limit rate needs at least (1 rad - turned during control)/3.5e-3 rad/s; the paper's
    # three totals fit no single rule (docs/paper-reproduction.md, "Table 2").
    assert_allclose(table2[math.pi / 2].turn_time_s, 358.168, rtol=1e-5)


def test_control_phase_ends_at_rest_at_the_rate_limit(table2):
    for r in table2.values():
        assert abs(r.hub_tilt_rate_rad_s[r.time_s <= r.control_time_s][-1]) <= 1e-12
        assert_allclose(r.final_triangle.sail_rate_rad_s, PAPER.max_sail_rate_rad_s,
                        rtol=1e-12)
        assert np.all(r.sail_rate_rad_s <= PAPER.max_sail_rate_rad_s * (1 + 1e-12))
        assert_allclose(r.energy_j, r.power_w * r.control_time_s, rtol=1e-15)  # eq (21)
        assert_allclose(r.rotation_angle_rad[-1], PAPER.turn_angle_rad, atol=1e-9)


def test_momentum_triangle_at_the_limit():
    theta = mt.tilt_for_sail_rate_rad(3.5e-3, PAPER)
    tri = mt.momentum_triangle(theta, PAPER)
    # Eq (25): L_sail = I_sail omega_sail = 40000 * 3.5e-3 = 140 N m s.
    assert_allclose(tri.sail_momentum, 140.0, rtol=1e-12)
    # Eq (29) holds at the solution (fixed point of delta, solved to ~1e-14 rad).
    assert_allclose(tri.film_lag_rad,
                    turning_edge_angle_rad(PAPER, tri.sail_rate_rad_s,
                                           math.sin(tri.spin_to_sail_rad)), atol=5e-13)
    # Eq (31), law of sines: sin(zeta) = L_w sin(gamma) / L_sail.
    assert_allclose(math.sin(tri.system_to_sail_rad),
                    20000.0 * math.sin(tri.system_tilt_rad) / 140.0, rtol=1e-12)
    # Its branch: the printed pi - asin(...) is obtuse, but the film lag shortens L_c
    # to 19998.6 < L_w cos(gamma) = 19999.5 N m s, so cos(zeta) > 0 (law of cosines):
    # zeta = pi/2 - 0.0065 rad, not pi/2 + 0.0065 (immaterial for sin(phi_) in (29)).
    cos_zeta = (20000.0 * math.cos(tri.system_tilt_rad) - tri.system_momentum) / 140.0
    assert_allclose(math.cos(tri.system_to_sail_rad), cos_zeta, rtol=1e-9)
    assert 0 < cos_zeta < 0.01
    # Eq (34) and (33).
    assert_allclose(tri.system_tilt_rad, theta - tri.hub_to_system_rad, rtol=1e-14)
    assert_allclose(tri.spin_to_sail_rad, tri.system_to_sail_rad + tri.hub_to_system_rad,
                    rtol=1e-14)
    # Equal momenta, delta -> 0: L_sail = 2 L sin(gamma/2) -> gamma = 2 asin(140/40000)
    # = 7.0000e-3 rad; delta shifts L_c by 1.4 N m s only, so gamma agrees to 1e-4.
    assert_allclose(tri.system_tilt_rad, 2 * math.asin(140.0 / 40000.0), rtol=1e-4)
    assert_allclose(theta, 0.0131893, rtol=1e-5)   # reported in the doc


def test_paper_conclusions_hold_in_the_reconstruction(table1, table2):
    # Paper, after Table 2: "time more than halved, energy almost seven times lower".
    for lam in LAMBDAS:
        assert table2[lam].turn_time_s < 0.5 * table1[lam].turn_time_s
        assert 6.0 < table1[lam].energy_j / table2[lam].energy_j < 7.0


def test_film_heavier_than_the_spin_inertia_is_refused():
    with pytest.raises(ParameterError, match="inertia_spin_kg_m2"):
        mt.momentum_triangle(0.01, PAPER.replace(film_areal_density_kg_m2=0.1))


def test_momentum_triangle_mirrors_a_negative_tilt():
    a, b = mt.momentum_triangle(0.01, PAPER), mt.momentum_triangle(-0.01, PAPER)
    assert_allclose([b.film_lag_rad, b.hub_to_system_rad, b.system_tilt_rad,
                     b.system_to_sail_rad, b.spin_to_sail_rad],
                    [-a.film_lag_rad, -a.hub_to_system_rad, -a.system_tilt_rad,
                     -a.system_to_sail_rad, -a.spin_to_sail_rad], rtol=1e-15)
    assert (b.system_momentum, b.sail_momentum) == (a.system_momentum, a.sail_momentum)
