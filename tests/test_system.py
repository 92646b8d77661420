"""The coupled rotor-TPJB system: statics against the rotor's weight, stepping invariants, divergence, Fig 4."""
import math

import numpy as np
import pytest

from tpjb_rig.errors import IntegrationDiverged
from tpjb_rig.model.params import load_config
from tpjb_rig.model.system import RotorBearingSystem

ISO = ["thd.enabled=false"]


@pytest.fixture(scope="module")
def iso_system():
    return RotorBearingSystem.from_config(overrides=ISO)


def weight_from_table_1(cfg):
    """Rotor weight from Table 1 alone (shaft + disk + journals), independent of the FE mass matrix."""
    s = cfg.rotor.shaft
    shaft = s.rho * math.pi * s.diameter ** 2 / 4 * s.length
    return (shaft + cfg.rotor.disk.mass + 2 * cfg.rotor.journal.mass) * cfg.gravity


def test_static_load_is_carried_at_2000_rpm_with_the_journal_near_the_lower_pads(iso_system):
    eq = iso_system.equilibrium(2000.0)
    W = weight_from_table_1(iso_system.cfg)
    carried = eq.bearing_force[:, 1].sum()
    assert carried == pytest.approx(W, rel=5e-3)
    assert abs(eq.bearing_force[:, 0].sum()) < 1e-3 * W
    X, Y = eq.journal[0]
    C_b = iso_system.bearing.C_b
    assert Y < -0.4 * C_b and abs(X) < 0.1 * abs(Y)          # sunk towards the load, between pads 4 and 5
    _, _, _, diag = iso_system.bearing.evaluate(X, Y, 0, 0, eq.delta[0], np.zeros(5), 2000 * math.pi / 30, 0.0396)
    loaded = np.argsort(diag[:, 0])[-2:]
    assert set(loaded) == {3, 4}                                # pads at 234 and 306 deg carry the load
    assert diag[3:, 3].max() < diag[:3, 3].min()               # and have the thinnest films


def test_block_size_does_not_change_the_trajectory(iso_system):
    a = iso_system.stepper(8000.0, 0.01, 10000.0)
    b = iso_system.stepper(8000.0, 0.01, 10000.0)
    one = a.advance(120)
    parts = [b.advance(n) for n in (7, 50, 1, 62)]
    joined = np.concatenate([p.journal for p in parts])
    np.testing.assert_array_equal(one.journal, joined)
    np.testing.assert_array_equal(one.pad_tilt, np.concatenate([p.pad_tilt for p in parts]))
    assert np.array_equal(one.keyphasor.t, np.concatenate([p.keyphasor.t for p in parts]))


def test_physical_state_continues_the_run(iso_system):
    a = iso_system.stepper(8000.0, 0.01, 10000.0)
    a.advance(100)
    x = a.state()
    t = a._integ.t
    ref = a.advance(50)
    b = iso_system.stepper(8000.0, 0.01, 10000.0, initial_state=x, t0=t, phi0=a.drive.profile.phi(t))
    # b's first samples are on its own grid (t0 + k/fs): compare on a common time by interpolation
    blk = b.advance(60)
    xr = np.interp(blk.t[5:40], ref.t, ref.journal[:, 0, 1])
    scale = np.ptp(ref.journal[:, 0, 1]) + 1e-9
    assert np.max(np.abs(blk.journal[5:40, 0, 1] - xr)) < 2e-2 * scale


def test_diverging_run_raises_with_time_speed_and_state():
    s = RotorBearingSystem.from_config(overrides=ISO + ["numerics.divergence.max_displacement_over_Cp=0.5"])
    st = s.stepper(3000.0, 0.3, 10000.0)
    with pytest.raises(IntegrationDiverged) as err:
        for _ in range(50):
            st.advance(100)
    e = err.value
    assert e.t > 0 and e.speed_rpm == pytest.approx(3000.0) and e.state is not None
    assert "film collapse" in e.reason and "rpm" in str(e)


def test_speed_ramp_and_unbalance_step_reach_the_samples(iso_system):
    st = iso_system.stepper(6000.0, 0.005, 10000.0)
    st.advance(200)
    st.set_speed(6600.0, ramp_rpm_per_s=20000.0)
    b = st.advance(400)
    assert np.polyfit(b.t[5:250], b.speed_rpm[5:250], 1)[0] == pytest.approx(20000.0, rel=1e-6)
    assert b.speed_rpm[-1] == pytest.approx(6600.0)
    before = np.ptp(st.advance(300).disk[:, 1])
    st.set_unbalance(0.02)
    blk = st.advance(600)
    assert np.all(blk.unbalance == 0.02)
    assert np.ptp(blk.disk[-300:, 1]) > 2.0 * before


def test_smooth_and_rough_surfaces_give_the_same_orbit_at_6000_rpm():
    """Paper Fig 4: hydrodynamic regime, the average-flow model reduces to the smooth Reynolds equation."""
    orbits = {}
    for model in ("rough", "smooth"):
        s = RotorBearingSystem.from_config(overrides=ISO + [f"surface.model={model}"])
        r = s.simulate(6000.0, 0.0346, revolutions=30, sample_rate=6000.0, transient_revolutions=25)
        assert r.mean_impact_force == 0.0 or model == "rough"
        orbits[model] = r.steady
    a, b = orbits["rough"], orbits["smooth"]
    for getter in (lambda s: s.journal[:, 0, 0], lambda s: s.journal[:, 0, 1], lambda s: s.disk[:, 1]):
        ra, rb = getter(a), getter(b)
        assert np.max(np.abs(ra - rb)) < 0.02 * np.ptp(rb)
    assert np.all(a.h_min > 4 * math.sqrt(2) * 0.4e-6)       # H > 4 everywhere: no asperity contact


def continued_run(system):
    """(the next 80 samples of a run, the same 80 from a new stepper seeded with its state()/phase at st.t)."""
    a = system.stepper(9000.0, 0.02, 10000.0)
    a.advance(137)
    t, x, phase = a.t, a.state(), a.phase
    ref = a.advance(80)
    b = system.stepper(9000.0, 0.02, 10000.0, initial_state=x, t0=t, phi0=phase)
    return ref, b.advance(80)


def test_state_at_the_next_sample_continues_the_trajectory_exactly(iso_system):
    """state()/phase at st.t seed a new stepper whose samples continue the original ones (fast path)."""
    ref, blk = continued_run(iso_system)
    np.testing.assert_allclose(blk.t, ref.t, rtol=0, atol=1e-12)
    scale = np.ptp(ref.journal[:, 0, 1])
    assert np.max(np.abs(blk.journal[:, 0, 1] - ref.journal[:, 0, 1])) < 1e-3 * scale
    assert np.max(np.abs(blk.disk[:, 1] - ref.disk[:, 1])) < 1e-3 * np.ptp(ref.disk[:, 1])


def test_scipy_stepper_state_and_phase_continue_the_trajectory_like_the_fast_one(iso_system):
    """The one stepper contract: state()/phase at st.t on the scipy engine too."""
    ref, blk = continued_run(RotorBearingSystem.from_config(overrides=ISO + ["numerics.integrator.method=scipy-BDF"]))
    np.testing.assert_allclose(blk.t, ref.t, rtol=0, atol=1e-12)
    assert np.max(np.abs(blk.journal[:, 0, 1] - ref.journal[:, 0, 1])) < 1e-3 * np.ptp(ref.journal[:, 0, 1])


def test_every_stepper_satisfies_the_stepper_protocol(iso_system):
    from tpjb_rig.model.integrate import FastStepper, Stepper, StepperProtocol
    from tpjb_rig.model.linear_rotor import LinearRotorSystem
    fast = iso_system.stepper(6000.0, 0.01, 10000.0)
    slow = RotorBearingSystem.from_config(overrides=ISO + ["numerics.integrator.method=scipy-BDF"]).stepper(
        6000.0, 0.01, 10000.0)
    lin = LinearRotorSystem.from_config().stepper(6000.0, 0.01, 10000.0, phi0=1.0)
    assert isinstance(fast, FastStepper) and isinstance(slow, Stepper)
    for st in (fast, slow, lin):
        assert isinstance(st, StepperProtocol)
        assert 0.0 <= st.phase < 2 * math.pi
    assert lin.phase == pytest.approx(1.0)


def test_state_layout_names_the_blocks_of_the_physical_state(iso_system):
    lay = iso_system.physical_layout
    st = iso_system.stepper(6000.0, 0.01, 10000.0)
    x = st.state()
    assert x.size == lay.size and lay.n_q == iso_system.rotor.n_dof
    eq = iso_system.equilibrium(6000.0)
    np.testing.assert_allclose(x[lay.q], eq.U, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x[lay.delta].reshape(2, -1), eq.delta, rtol=0, atol=1e-15)
    assert [b.stop - b.start for b in lay.blocks] == [lay.n_q, lay.n_q, lay.n_tilts, lay.n_tilts]
