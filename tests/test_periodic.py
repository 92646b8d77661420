"""Shooting, Floquet multipliers and continuation against known answers (harmonic balance, Mathieu characteristic
values, matrix exponentials) and against long time integrations of the rotor-bearing model."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.special import mathieu_a, mathieu_b

from tests.periodic_systems import (TWO_PI, duffing_fold_speeds, duffing_rotor_problem, linear_problem,
                                    mathieu_problem)
from tpjb_rig.analysis.continuation import continue_orbits
from tpjb_rig.analysis.periodic import floquet, harmonic, shoot
from tpjb_rig.errors import ShootingNotConverged
from tpjb_rig.model.variational import period_map

W0, ZETA, K3, ECC = TWO_PI * 100.0, 0.02, 4.0e9, 2.0e-4


def test_monodromy_is_the_derivative_of_the_period_map():
    prob = duffing_rotor_problem(1.1 * W0)
    x0 = np.array([2e-3, -1e-3, 0.5, 1.0])
    M = period_map(prob, x0, 1, 400).monodromy
    fd = np.empty_like(M)
    for j in range(4):
        d = np.zeros(4)
        d[j] = 1e-7 * max(abs(x0[j]), 1e-3)
        fd[:, j] = (period_map(prob, x0 + d, 1, 400, False).x_end - period_map(prob, x0 - d, 1, 400, False).x_end) / (2 * d[j])
    assert np.max(np.abs(M - fd)) <= 1e-5 * np.max(np.abs(M))


def test_duffing_rotor_frequency_response_and_folds_match_harmonic_balance():
    """Isotropic Duffing rotor: the circular whirl makes harmonic balance exact, so the continued branch must satisfy
    the HB amplitude equation and pass both folds (multiplier +1) where its cubic has a double root."""
    scale = np.array([3e-3, 3e-3, 3e-3 * W0, 3e-3 * W0])
    br = continue_orbits(lambda W: duffing_rotor_problem(W, W0, ZETA, K3, ECC), 0.9 * W0, 1.3 * W0,
                         steps_per_period=800, ds=0.02, ds_max=0.1, max_steps=300, x_scale=scale,
                         switch_period_doubling=False, parameter_name="W")[0]
    assert br.points[-1].parameter >= 1.3 * W0          # went through both folds to the end of the range
    for p in br.points:
        W, u = p.parameter, p.x0[0] ** 2 + p.x0[1] ** 2
        hb = u * ((W0 ** 2 - W ** 2 + K3 * u) ** 2 + (2 * ZETA * W0 * W) ** 2)
        assert abs(hb / (ECC * W * W) ** 2 - 1.0) < 5e-3
    folds = sorted(b.parameter for b in br.bifurcations if b.kind == "fold")
    expected = duffing_fold_speeds(W0, ZETA, K3, ECC, 0.9 * W0, 1.3 * W0)
    assert len(folds) == 2 and len(expected) == 2
    np.testing.assert_allclose(folds, expected, rtol=5e-4)
    # the points between the two folds along the arclength (the middle branch) are the unstable ones
    f_hi, f_lo = sorted((b for b in br.bifurcations if b.kind == "fold"), key=lambda b: b.after_point)
    unstable = [i for i, p in enumerate(br.points) if not p.stable]
    assert unstable == list(range(f_hi.after_point + 1, f_lo.after_point + 1))
    mid = br.points[(unstable[0] + unstable[-1]) // 2]
    assert floquet(np.diag(mid.multipliers)).kind == "fold"


def test_mathieu_trivial_orbit_period_doubles_at_the_characteristic_values():
    """x'' + (a - 2q cos 2t) x + x^3 = 0: x = 0 (period pi) has the multiplier -1 exactly at a = b_1(q) and a_1(q)
    (Mathieu functions se_1, ce_1 of period 2 pi; Abramowitz & Stegun 20.2, scipy.special); the switched branch
    has period 2 pi and, near a_1, the first-order harmonic-balance amplitude A^2 = 4 (a_1 - a) / 3."""
    q = 0.5
    branches = continue_orbits(lambda a: mathieu_problem(a, q), 0.2, 1.8, steps_per_period=400, ds=0.02, ds_max=0.05,
                               max_steps=200, x_scale=np.array([0.1, 0.1]), max_branches=3, parameter_name="a")
    pd = sorted(b.parameter for b in branches[0].bifurcations if b.kind == "period_doubling")
    np.testing.assert_allclose(pd, [mathieu_b(1, q), mathieu_a(1, q)], rtol=5e-4)
    assert [b.period for b in branches[1:]] == [2, 2]
    a1 = mathieu_a(1, q)
    ce1 = next(b for b in branches[1:] if abs(b.points[0].parameter - a1) < 1e-2)
    near = [p for p in ce1.points[1:] if 0.005 < a1 - p.parameter < 0.05]
    assert near
    for p in near:
        A_hb = math.sqrt(4.0 * (a1 - p.parameter) / 3.0)
        assert abs(abs(p.x0[0]) / A_hb - 1.0) < 0.08
        x_half = period_map(mathieu_problem(p.parameter, q), p.x0, 1, 400, False).x_end
        assert np.linalg.norm(x_half - p.x0) > 0.5 * abs(p.x0[0])       # not period pi: period doubled


def _jeffcott():
    from tpjb_rig.model.linear_rotor import LinearRotorSystem
    return LinearRotorSystem.from_config(k_bearing=2.0e8, c_bearing=2.0e5)


@pytest.mark.parametrize("speed_rpm", [3000.0, 10000.0])
def test_linear_jeffcott_multipliers_are_exp_lambda_T_and_orbit_is_the_steady_response(speed_rpm):
    js = _jeffcott()
    W = speed_rpm * TWO_PI / 60.0
    F = js.unbalance_force_amplitude(0.0346, W)
    Minv = np.linalg.inv(js.M)
    z = np.zeros(6)
    prob = linear_problem(js.A, np.concatenate([z, Minv @ F.real]), np.concatenate([z, -Minv @ F.imag]),
                          np.concatenate([z, Minv @ js.f_gravity]), W)
    prob.atol = np.full(12, 1e-12)
    orb = shoot(prob, np.zeros(12), steps_per_period=800)
    T = TWO_PI / W
    expected = np.exp(np.linalg.eigvals(js.A) * T)
    E = expm(js.A * T)
    # rows and columns in m and m/s: compare in the similarity-scaled basis (same eigenvalues)
    D = np.diag(np.r_[np.ones(6), np.full(6, 1.0 / W)])
    assert np.linalg.norm(np.linalg.solve(D, (orb.monodromy - E) @ D)) < 1e-3 * np.linalg.norm(np.linalg.solve(D, E @ D))
    for mu in expected:
        assert np.min(np.abs(orb.floquet.multipliers - mu)) < 2e-3 * max(abs(mu), 0.1)
    x_exact = js.steady_state(speed_rpm, 0.0346, 0.0)
    assert np.max(np.abs(orb.x0[:6] - x_exact[:6])) < 2e-3 * np.max(np.abs(x_exact[:6] - js.q_static))


def test_floquet_names_the_way_stability_is_lost():
    rot = lambda r, th: r * np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    assert floquet(np.diag([1.2, 0.5])).kind == "fold"
    assert floquet(np.diag([-1.2, 0.5])).kind == "period_doubling"
    f = floquet(rot(1.1, 1.0))
    assert f.kind == "neimark_sacker" and not f.stable and f.n_unstable == 2
    assert floquet(np.diag([0.9, -0.3])).stable and floquet(np.diag([0.9, -0.3])).n_neutral == 0
    assert floquet(np.diag([1.0, 0.5])).n_neutral == 1


def test_shooting_that_does_not_converge_raises_with_the_residual_history():
    prob = duffing_rotor_problem(1.1 * W0)
    with pytest.raises(ShootingNotConverged) as e:
        shoot(prob, np.zeros(4), steps_per_period=200, max_iter=1, tol=1e-30)
    assert len(e.value.residual_history) >= 2 and "residual history" in str(e.value)
    with pytest.raises(ValueError, match="period"):
        shoot(prob, np.zeros(4), period=13)


# ------------------------------------------------------------------------------------------ the rotor model
@pytest.fixture(scope="module")
def rotor():
    from tpjb_rig.model.system import RotorBearingSystem
    return RotorBearingSystem.from_config()


def _rotor_1x(prob, orb):
    ch = prob.outputs(orb.trajectory)
    return np.array([abs(harmonic(ch["journal"][:, 0, 0])), abs(harmonic(ch["journal"][:, 0, 1])),
                     abs(harmonic(ch["disk"][:, 0])), abs(harmonic(ch["disk"][:, 1]))])


def _integrated_1x(rotor, speed, x_phys, revolutions, n_per_rev=200):
    fs = n_per_rev * speed / 60.0
    st = rotor.stepper(speed, 0.0346, fs, initial_state=x_phys)
    blk = st.advance(revolutions * n_per_rev + 1)
    last = slice(len(blk.t) - n_per_rev - 1, len(blk.t))
    return np.array([abs(harmonic(blk.journal[last, 0, 0])), abs(harmonic(blk.journal[last, 0, 1])),
                     abs(harmonic(blk.disk[last, 0])), abs(harmonic(blk.disk[last, 1]))])


@pytest.mark.parametrize("speed", [6000.0, 10000.0])
def test_rotor_orbit_is_where_a_long_integration_ends(rotor, speed):
    """The NDF integration (another integrator) started 2 % off the shooting orbit converges to it: 1X amplitudes
    of journal and disk within 0.5 % after 400 revolutions; every multiplier inside the unit circle."""
    from tpjb_rig.model.variational import rotor_problem
    prob = rotor_problem(rotor, speed, 0.0346)
    orb = shoot(prob, warmup_periods=10)
    assert orb.floquet.stable and orb.floquet.max_modulus < 1.0
    x = orb.x0.copy()
    lay = prob.dynamics.lay
    x[lay.q] *= 1.02
    x[lay.qd] *= 1.02
    a_int = _integrated_1x(rotor, speed, prob.to_physical(x), 400)
    np.testing.assert_allclose(_rotor_1x(prob, orb), a_int, rtol=5e-3)


@pytest.mark.slow
@pytest.mark.parametrize("speed", [6000.0, 10000.0])
def test_rotor_orbit_equals_the_end_of_a_2400_revolution_integration(rotor, speed):
    from tpjb_rig.model.variational import rotor_problem
    prob = rotor_problem(rotor, speed, 0.0346)
    orb = shoot(prob, warmup_periods=10)
    assert orb.floquet.stable
    a_int = _integrated_1x(rotor, speed, None, 2400)
    np.testing.assert_allclose(_rotor_1x(prob, orb), a_int, rtol=5e-3)
