"""TPJB (Eqs 11-24): published plain-bearing and tilting-pad coefficient tables, grid convergence, the paper
bearing's static position, rub robustness, and numba == numpy."""
import numpy as np
import pytest
from numba import njit
from scipy import optimize

from tpjb_rig.errors import ConfigError
from tpjb_rig.model import reynolds
from tpjb_rig.model.bearing import TPJB, Equilibrium
from tpjb_rig.model.params import load_config

SMOOTH = dict(model="smooth", sigma_journal=0.4e-6, sigma_pad=0.4e-6, gamma=1.0, eta_beta_sigma=0.05,
              sigma_star_over_beta=1e-3, E_prime=222e9, hardness=493e6, friction_coefficient=0.1,
              H_contact_max=4.0, H_flow_min=0.5)
R, C, MU, OMEGA = 0.05, 1e-4, 0.02, 300.0
# Someya / Lund & Thomsen frame: x = load direction (-Y here), y = +X (x -> y is the rotation direction)
T_SOMEYA = np.array([[0.0, -1.0], [1.0, 0.0]])
PAPER_OMEGA = 2000.0 * np.pi / 30.0


def paper_cfg(**over):
    return load_config("config/paper.yaml", overrides=over or None)


def half_rotor_weight(cfg):
    """Half the rotor weight: shaft + disk + both journal masses, over two bearings (Table 1)."""
    s = cfg.rotor.shaft
    m = s.rho * np.pi * s.diameter ** 2 / 4 * s.length + cfg.rotor.disk.mass + 2 * cfg.rotor.journal.mass
    return 0.5 * m * cfg.gravity


def sommerfeld(b, W):
    return MU * (OMEGA / (2 * np.pi)) * b.L * 2 * R * (R / C) ** 2 / W


def plain_point(b, eps):
    """Locked-pad plain bearing at eccentricity eps: attitude with the film force along +Y (load -Y)."""
    z = np.zeros(b.n_pads)

    def fx(a):
        return b.evaluate(eps * C * np.cos(a), eps * C * np.sin(a), 0, 0, z, z, OMEGA, MU)[0]

    al = np.radians(np.linspace(181.0, 359.0, 90))
    v = np.array([fx(a) for a in al])
    i = np.flatnonzero(v[:-1] * v[1:] < 0)[0]
    a = optimize.brentq(fx, al[i], al[i + 1], xtol=1e-14)
    X, Y = eps * C * np.cos(a), eps * C * np.sin(a)
    FX, FY, M, _ = b.evaluate(X, Y, 0, 0, z, z, OMEGA, MU)
    assert FY > 0
    eq = Equilibrium(X, Y, z, np.array([FX, FY]), M, True, 0.0)
    K, Cm = b.reduced_coefficients(eq, OMEGA, MU)
    Ks = T_SOMEYA @ K @ T_SOMEYA.T * C / FY
    Bs = T_SOMEYA @ Cm @ T_SOMEYA.T * C * OMEGA / FY
    return sommerfeld(b, FY), np.degrees(a) - 270.0, Ks, Bs


def close(value, ref, rel, abs_=0.0):
    return abs(value - ref) <= rel * abs(ref) + abs_


# Lund & Thomsen (1978), tribology.md 8.2: S, eps, phi, Kxx, Kxy, Kyx, Kyy, Bxx, Bxy, Byy
LUND_THOMSEN = {
    0.5: [(1.656, 0.244, 65.85, 1.69, 5.06, -2.20, 1.95, 9.93, 2.15, 4.80),
          (0.580, 0.477, 51.01, 2.67, 3.70, -0.78, 1.75, 6.96, 1.94, 2.40),
          (0.244, 0.655, 40.25, 4.21, 3.74, -0.13, 1.64, 6.87, 1.82, 1.54)],
    1.0: [(0.991, 0.150, 70.58, 1.56, 7.29, -2.16, 1.52, 14.66, 1.58, 4.49),
          (0.235, 0.460, 49.27, 2.19, 3.57, -0.80, 1.55, 7.36, 1.89, 2.19)],
}


@pytest.mark.parametrize("LD,row", [(LD, r) for LD, rows in LUND_THOMSEN.items() for r in rows])
def test_two_axial_groove_bearing_matches_lund_thomsen(LD, row):
    b = TPJB(R, C, 0.0, LD * 2 * R, [90.0, 270.0], 160.0, 0.5, 0.0, 1.0, SMOOTH, 41, 13, locked=True)
    S, phi, Ks, Bs = plain_point(b, row[1])
    assert close(S, row[0], 0.02)
    assert abs(phi - row[2]) < 0.5
    for got, ref in zip((Ks[0, 0], Ks[0, 1], Ks[1, 0], Ks[1, 1]), row[3:7]):
        assert close(got, ref, 0.03, 0.05)
    for got, ref in zip((Bs[0, 0], Bs[0, 1], Bs[1, 1]), row[7:]):
        assert close(got, ref, 0.05)
    assert close(Bs[1, 0], Bs[0, 1], 0.01)   # damping of a Reynolds film is symmetric


# Someya Table 1 (two axial grooves, L/D = 0.5): S, eps, phi, Kxx, Kxy, Kyx, Kyy, Bxx, Bxy, Byx, Byy
SOMEYA_PLAIN = [(0.517, 0.5, 51.1, 2.89, 3.57, -0.924, 2.03, 6.81, 2.10, 2.10, 2.60),
                (0.187, 0.7, 38.2, 4.92, 3.88, 0.0235, 1.83, 7.32, 2.16, 2.16, 1.70)]


@pytest.mark.parametrize("row", SOMEYA_PLAIN)
def test_two_axial_groove_bearing_matches_someya_load_direction(row):
    # Someya's groove geometry is not in the transcription; 2 x 160 deg pads reproduce S, phi and the
    # load-direction row (Kxx, Kxy, Bxx); his horizontal terms differ by 10-20 % (not compared, see report).
    b = TPJB(R, C, 0.0, 0.5 * 2 * R, [90.0, 270.0], 160.0, 0.5, 0.0, 1.0, SMOOTH, 41, 13, locked=True)
    S, phi, Ks, Bs = plain_point(b, row[1])
    assert close(S, row[0], 0.03)
    assert abs(phi - row[2]) < 2.0
    assert close(Ks[0, 0], row[3], 0.03)
    assert close(Ks[0, 1], row[4], 0.04)
    assert close(Bs[0, 0], row[7], 0.04)


# Someya Table 5, 4-pad TPJB, LBP, L/D = 0.5, m = 0: S, eps, Kxx (= Kyy), Bxx (= Byy)
SOMEYA_LBP = [(1.59, 0.3, 1.46, 4.37), (1.05, 0.4, 1.68, 3.61), (0.756, 0.5, 1.94, 3.33), (0.550, 0.6, 2.26, 3.21),
              (0.381, 0.7, 2.65, 3.06), (0.259, 0.8, 3.15, 3.01), (0.168, 0.9, 3.72, 2.97), (0.103, 1.0, 4.47, 2.99),
              (0.0576, 1.1, 5.63, 3.11)]


@pytest.fixture(scope="module")
def someya_tpjb():
    # 80 deg pads, centred pivots at 45/135/225/315 deg (load towards 270 deg, between pads); t_p = 0 so the
    # (tiny) viscous-shear pad moment has no lever arm, like the pressure-only databook model
    return TPJB(R, C, 0.0, 0.5 * 2 * R, [45.0, 135.0, 225.0, 315.0], 80.0, 0.5, 0.0, 1.0, SMOOTH, 25, 9)


@pytest.mark.parametrize("row", SOMEYA_LBP)
def test_four_pad_tpjb_matches_someya_lbp_table(someya_tpjb, row):
    b = someya_tpjb
    S0, eps, K0, B0 = row
    X, Y = 0.0, -eps * C
    d, loaded = b.pad_equilibrium(X, Y, OMEGA, MU)
    FX, FY, M, _ = b.evaluate(X, Y, 0, 0, d, None, OMEGA, MU)
    assert np.abs(b.normal_moments(X, Y, d, OMEGA, MU)[loaded]).max() < 1e-9 * FY * b.R_p
    eq = Equilibrium(X, Y, d, np.array([FX, FY]), M, True, 0.0, loaded)
    K, Cm = b.reduced_coefficients(eq, OMEGA, MU)
    assert close(sommerfeld(b, FY), S0, 0.05)
    assert close(K[1, 1] * C / FY, K0, 0.06)
    assert close(Cm[1, 1] * C * OMEGA / FY, B0, 0.06)
    assert abs(K[0, 1]) < 0.05 * K[1, 1]   # a TPJB has almost no cross-coupled stiffness (viscous shear: ~2 %)


@pytest.fixture(scope="module")
def paper_eq():
    cfg = paper_cfg()
    b = TPJB.from_config(cfg)
    W = np.array([0.0, -half_rotor_weight(cfg)])
    return cfg, b, W, b.static_equilibrium(W, PAPER_OMEGA, cfg.lubricant.mu_ref)


def test_paper_bearing_at_2000_rpm_sits_on_the_two_lower_pads(paper_eq):
    cfg, b, W, eq = paper_eq
    assert 6000.0 < -W[1] < 7000.0
    assert np.hypot(*(eq.F + W)) <= 0.005 * np.hypot(*W)
    assert -0.95 * b.C_b < eq.Y < -0.4 * b.C_b and abs(eq.X) < 0.05 * b.C_b
    _, _, M, diag = b.evaluate(eq.X, eq.Y, 0, 0, eq.delta, None, PAPER_OMEGA, cfg.lubricant.mu_ref)
    hydro = diag[:, 0]
    assert hydro[3] + hydro[4] > 0.9 * np.hypot(*W)       # pads 4, 5 (234, 306 deg) carry the load
    assert hydro[3] == pytest.approx(hydro[4], rel=0.15)   # roughly symmetric about the load line
    assert (diag[:, 1] == 0).all()                          # no asperity contact in the static state
    Mn = b.normal_moments(eq.X, eq.Y, eq.delta, PAPER_OMEGA, cfg.lubricant.mu_ref)
    assert np.abs(Mn[eq.loaded]).max() < 1e-9 * np.hypot(*W) * b.R_p   # static pad balance
    assert np.abs(M).max() < 0.01 * np.hypot(*W) * b.t_p                # what is left: the viscous-shear moment


def test_forces_converge_under_grid_refinement(paper_eq):
    cfg, b, W, eq = paper_eq
    fine = TPJB.from_config(cfg, n_theta=2 * b.n_theta - 1, n_z=2 * b.n_z - 1)
    mu = cfg.lubricant.mu_ref
    # a realistic loaded, moving state near the static one (rough model)
    state = (eq.X + 0.1 * b.C_b, eq.Y - 0.1 * b.C_b, 2e-3, -1e-3, eq.delta, np.full(b.n_pads, 0.01), PAPER_OMEGA, mu)
    F0, M0, d0 = np.array(b.evaluate(*state)[:2]), *b.evaluate(*state)[2:]
    F1, M1, d1 = np.array(fine.evaluate(*state)[:2]), *fine.evaluate(*state)[2:]
    assert np.hypot(*(F1 - F0)) < 0.01 * np.hypot(*F0)
    loaded = d0[:, 0] > 0.1 * d0[:, 0].max()
    assert np.all(np.abs(d1[loaded, 0] / d0[loaded, 0] - 1) < 0.01)


def random_states(b, rng, n):
    for _ in range(n):
        # up to C_b + 10 um: asperity contact and h <= 0 on some pads, but H > -30, where the numpy reference
        # of the asperity pressure (scipy pbdv) is still finite
        e = rng.uniform(0.2, 1.0) * (b.C_b + 10e-6)
        a = rng.choice(b.theta_pivot) + rng.normal(0, 0.2)   # towards a pad
        yield (e * np.cos(a), e * np.sin(a), rng.normal(0, 5e-3), rng.normal(0, 5e-3),
               rng.normal(0, 5e-4, b.n_pads), rng.normal(0, 0.05, b.n_pads), rng.uniform(50, 1500),
               rng.uniform(0.01, 0.04, (b.n_pads, b.n_theta)))


@pytest.mark.parametrize("model,sigma_pad", [("rough", 0.4e-6), ("rough", 1.0e-6), ("smooth", 0.4e-6)])
def test_numba_kernel_matches_numpy_reference(model, sigma_pad):
    # sigma_pad != sigma_journal switches on the shear-flow (phi_s) and phi_fs terms
    b = TPJB.from_config(paper_cfg(**{"surface.model": model, "surface.sigma_pad": sigma_pad}))
    rng = np.random.default_rng(3)
    contact_seen = False
    for st in random_states(b, rng, 6):
        FX, FY, M, diag = b.evaluate(*st)
        rX, rY, rM, rdiag = b.evaluate_reference(*st)
        Fs = np.hypot(FX, FY)
        assert abs(FX - rX) <= 1e-10 * Fs and abs(FY - rY) <= 1e-10 * Fs
        assert np.abs(M - rM).max() <= 1e-10 * Fs * b.R_p
        scale = np.maximum(np.abs(rdiag).max(axis=0), 1e-300)
        assert (np.abs(diag - rdiag) <= 1e-10 * scale).all()
        contact_seen |= bool((diag[:, 1] > 0).any())
    assert contact_seen == (model == "rough")


def test_kernel_is_callable_from_compiled_code():
    b = TPJB.from_config(paper_cfg())

    @njit
    def two_calls(kernel, args, X, Y, d, dd, mu, F, M, diag, Fp):
        p, ip, padp, trig, wz, cav, ab, ph, wk = args
        kernel(X, Y, 0.0, 0.0, d, dd, 500.0, mu, p, ip, padp, trig, wz, cav, ab, ph, wk, F, M, diag, Fp)
        return kernel(X, Y, 0.0, 0.0, d, dd, 500.0, mu, p, ip, padp, trig, wz, cav, ab, ph, wk, F, M, diag, Fp)

    d = np.zeros(b.n_pads)
    mu = np.full((b.n_pads, b.n_theta), 0.03)
    F, M, diag, Fp = np.zeros(2), np.zeros(b.n_pads), np.zeros((b.n_pads, 5)), np.zeros((b.n_pads, 2))
    it = two_calls(b.kernel, b.kernel_args, 0.0, -0.5 * b.C_b, d, d.copy(), mu, F, M, diag, Fp)
    assert it == b.n_pads   # warm-started active sets: one solve per pad on the repeated call
    FX, FY, M2, _ = b.evaluate_reference(0.0, -0.5 * b.C_b, 0.0, 0.0, d, d, 500.0, 0.03)
    assert F[1] == pytest.approx(FY, rel=1e-10) and F.sum() == pytest.approx(FX + FY, rel=1e-10)
    assert np.allclose(Fp.sum(axis=0), F, rtol=1e-12)


def test_smooth_and_rough_models_agree_for_thick_films():
    rough = TPJB.from_config(paper_cfg())
    smooth = TPJB.from_config(paper_cfg(**{"surface.model": "smooth"}))
    st = (0.0, -0.3 * rough.C_b, 1e-3, 0.0, np.full(5, 1e-4), np.zeros(5), 1000.0, 0.02)
    FXr, FYr, Mr, dr = rough.evaluate(*st)
    FXs, FYs, Ms, ds = smooth.evaluate(*st)
    assert dr[:, 3].min() / rough.sigma > 30.0       # H >> 3 everywhere
    assert np.hypot(FXr - FXs, FYr - FYs) < 0.01 * np.hypot(FXs, FYs)
    assert np.abs(Mr - Ms).max() < 0.01 * np.abs(Ms).max()


def test_rub_gives_finite_forces_and_growing_contact():
    b = TPJB.from_config(paper_cfg())
    mu = 0.0396
    thp = b.theta_pivot[4]
    contact, prev_h = [], None
    # push the journal into pad 5 along its pivot line (film there: C_b - e), from H ~ 9 to nominal interpenetration
    for e in np.linspace(0.965, 1.08, 14) * b.C_b:
        F = b.evaluate(e * np.cos(thp), e * np.sin(thp), 0.0, 0.0, np.zeros(5), np.zeros(5), PAPER_OMEGA, mu)
        FX, FY, M, diag = F
        assert np.isfinite([FX, FY]).all() and np.isfinite(M).all() and np.isfinite(diag).all()
        contact.append(diag[4, 1])
        prev_h = diag[4, 3]
    assert prev_h <= 0.0                         # nominal interpenetration reached
    contact = np.array(contact)
    assert contact[0] == 0.0 and contact[-1] > 1e4
    on = contact > 0
    assert np.all(np.diff(contact[on]) > 0.0) and on[-5:].all()
    ref = b.evaluate_reference(e * np.cos(thp), e * np.sin(thp), 0.0, 0.0, np.zeros(5), np.zeros(5), PAPER_OMEGA, mu)
    assert np.isfinite(ref[3]).all()


def test_viscosity_field_and_scalar_agree_and_scale_the_film_force():
    b = TPJB.from_config(paper_cfg(**{"surface.model": "smooth"}))
    st = (0.0, -0.5 * b.C_b, 0.0, 0.0, np.zeros(5), np.zeros(5), 800.0)
    a = b.evaluate(*st, 0.02)
    f = b.evaluate(*st, np.full((5, b.n_theta), 0.02))
    two = b.evaluate(*st, 0.04)
    assert a[1] == f[1]
    assert two[1] == pytest.approx(2 * a[1], rel=1e-12)   # isoviscous Reynolds: p is linear in mu
    with pytest.raises(ValueError, match="mu"):
        b.evaluate(*st, np.full((5, 3), 0.02))


def test_static_equilibrium_balances_load_and_pad_moments(paper_eq):
    cfg, b, W, eq = paper_eq
    F2 = np.array(b.evaluate(eq.X, eq.Y, 0, 0, eq.delta, None, PAPER_OMEGA, cfg.lubricant.mu_ref)[:2])
    assert np.hypot(*(F2 + W)) < 1e-6 * np.hypot(*W)
    # a sideways load moves the journal sideways
    eq2 = b.static_equilibrium(np.array([2000.0, -6000.0]), PAPER_OMEGA, cfg.lubricant.mu_ref)
    assert eq2.X > eq.X + 0.05 * b.C_b


def test_reduced_stiffness_matches_finite_difference_of_equilibria(paper_eq):
    cfg, b, W, eq = paper_eq
    mu = cfg.lubricant.mu_ref
    K, Cm = b.reduced_coefficients(eq, PAPER_OMEGA, mu, Omega=1e-3)   # quasi-static: pads follow the journal
    dW = 0.01 * np.hypot(*W)
    eqx = b.static_equilibrium(W + np.array([dW, 0.0]), PAPER_OMEGA, mu, x0=np.array([eq.X, eq.Y]))
    eqy = b.static_equilibrium(W + np.array([0.0, dW]), PAPER_OMEGA, mu, x0=np.array([eq.X, eq.Y]))
    # F = -(K q) at the new equilibria: dF = -dW = -K dq
    dq = np.array([[eqx.X - eq.X, eqy.X - eq.X], [eqx.Y - eq.Y, eqy.Y - eq.Y]])
    assert np.allclose(K @ dq, np.eye(2) * dW, rtol=0.03, atol=0.03 * dW)
    assert (np.linalg.eigvals(Cm).real > 0).all()


def test_pad_inertia_lowers_the_reduced_stiffness_at_high_frequency(paper_eq):
    cfg, b, W, eq = paper_eq
    mu = cfg.lubricant.mu_ref
    K0, _ = b.reduced_coefficients(eq, PAPER_OMEGA, mu)
    Kl, _ = b.reduced_coefficients(eq, PAPER_OMEGA, mu, pad_inertia=True)
    Kh, _ = b.reduced_coefficients(eq, 20 * PAPER_OMEGA, mu, Omega=None, pad_inertia=False)
    assert np.all(np.isfinite(Kl)) and np.all(np.isfinite(Kh))
    Ki, _ = b.reduced_coefficients(eq, PAPER_OMEGA, mu, Omega=50 * PAPER_OMEGA, pad_inertia=True)
    assert Ki[1, 1] < K0[1, 1]


def test_bad_geometry_names_the_field():
    with pytest.raises(ConfigError, match="n_z"):
        TPJB(R, C, 0.0, 0.05, [90.0], 60.0, 0.5, 0.01, 1.0, SMOOTH, 20, 8)
    with pytest.raises(ConfigError, match="preload"):
        TPJB(R, C, 1.0, 0.05, [90.0], 60.0, 0.5, 0.01, 1.0, SMOOTH, 20, 9)
    with pytest.raises(ConfigError, match="surface.model"):
        TPJB(R, C, 0.0, 0.05, [90.0], 60.0, 0.5, 0.01, 1.0, dict(SMOOTH, model="wavy"), 20, 9)


def test_bearing_only_yaml_builds_the_same_bearing(tmp_path):
    cfg = paper_cfg()
    text = f"""
bearing:
  n_pads: 5
  pivot_angles_deg: [18.0, 90.0, 162.0, 234.0, 306.0]
  pad_arc_deg: 52.0
  pivot_offset: 0.5
  diameter: 0.125196
  length: 0.050
  preload: 0.3988
  pad_inertia: 0.0024
  pad_thickness: 0.05176
  journal_diameter: 0.125
"""
    path = tmp_path / "bearing.yaml"
    path.write_text(text)
    b1 = TPJB.from_config(str(path))
    b0 = TPJB.from_config(cfg)
    assert b1.C_p == pytest.approx(b0.C_p) and b1.n_pads == 5
    st = (0.0, -0.5 * b0.C_b, 0.0, 0.0, np.zeros(5), np.zeros(5), 800.0, 0.03)
    assert b1.evaluate(*st)[1] == pytest.approx(b0.evaluate(*st)[1], rel=1e-12)


def test_pad_moment_restores_the_tilt_of_a_loaded_pad(paper_eq):
    # dM_k/d delta_k < 0: the pad is statically stable about its pivot (the sign of tribology.md 6.3; the paper's
    # Eq 24 as extracted has the opposite overall sign, which would make every loaded pad unstable)
    cfg, b, W, eq = paper_eq
    mu = cfg.lubricant.mu_ref
    dd = 1e-3 * b.C_p / (b.R_p + b.t_p)
    Mp = b.evaluate(eq.X, eq.Y, 0, 0, eq.delta + dd, None, PAPER_OMEGA, mu)[2]
    Mm = b.evaluate(eq.X, eq.Y, 0, 0, eq.delta - dd, None, PAPER_OMEGA, mu)[2]
    assert np.all((Mp - Mm)[eq.loaded] < 0.0)


def test_exact_moment_reduces_to_the_small_angle_form_of_eq24():
    # M = -(R_p + t_p) int (p + p_a) sin(th - th_p) dA + int tau_pad [R_p - (R_p + t_p) cos(th - th_p)] dA (exact)
    # -> -(R + t_p) int (p + p_a)(th - th_p) dA - t_p int tau_pad dA for short arcs (Eq 24 up to its sign);
    # the difference shrinks like arc^2
    cfg = paper_cfg()
    worst = []
    for arc in (52.0, 20.0):
        b = TPJB(0.0625, 98e-6, 0.3988, 0.05, [18.0, 90.0, 162.0, 234.0, 306.0], arc, 0.5, 0.05176, 0.0024,
                 cfg.surface, 24, 9)
        st = dict(X=0.0, Y=-0.5 * b.C_b, delta=np.full(5, 2e-4), omega=PAPER_OMEGA, mu=0.0396)
        M = b.evaluate(st["X"], st["Y"], 0, 0, st["delta"], None, st["omega"], st["mu"])[2]
        wz = reynolds.simpson_weights(b.n_z, b.dz)
        err = []
        for k, f in enumerate(b.pad_fields(**st)):
            Np = f.p @ wz + b.L * f.p_a
            Tp = f.tau_pad @ wz
            rel = f.theta - b.theta_pivot[k]
            small = b.R_j * np.trapezoid(-(b.R_j + b.t_p) * rel * Np - b.t_p * Tp, f.theta)
            err.append(abs(small / M[k] - 1))
        worst.append(max(err))
    assert worst[0] < 0.15
    assert worst[1] < 0.25 * worst[0]


def test_pad_fields_from_the_kernel_match_the_reference_fields():
    b = TPJB.from_config(paper_cfg())
    st = (0.3 * b.C_b, -0.8 * b.C_b, np.full(5, 1e-4), PAPER_OMEGA, np.full((5, b.n_theta), 0.03))
    fast = b.pad_fields(*st, Xd=1e-3, deltad=np.full(5, 0.01))
    ref = b.pad_fields(*st, Xd=1e-3, deltad=np.full(5, 0.01), reference=True)
    for f, r in zip(fast, ref):
        for name in ("p", "dpdtheta", "tau_journal", "tau_pad", "q_theta", "p_a", "h"):
            a, e = getattr(f, name), getattr(r, name)
            assert np.abs(a - e).max() <= 1e-10 * max(np.abs(e).max(), 1e-300), name


def test_without_the_shear_moment_the_pad_moment_is_the_normal_stress_moment():
    b = TPJB.from_config(paper_cfg(), shear_moment=False)
    st = (0.1 * b.C_b, -0.6 * b.C_b, 0.0, 0.0, np.full(5, 3e-4), None, PAPER_OMEGA, 0.0396)
    M = b.evaluate(*st)[2]
    assert np.allclose(M, b.normal_moments(st[0], st[1], st[4], PAPER_OMEGA, 0.0396), rtol=1e-12, atol=0.0)
    assert np.allclose(M, b.evaluate_reference(*st)[2], rtol=1e-10)
    full = TPJB.from_config(paper_cfg(), shear_moment=True).evaluate(*st)[2]
    assert np.all(full < M)   # the pad drag (along +theta, inboard of the pivot) adds a negative moment


def test_operating_point_reports_the_coefficients_with_and_without_pad_inertia():
    """The pad inertia J_p in the synchronous reduction matters more at high speed and vanishes with J_p."""
    from tpjb_rig.model.operating_point import bearing_operating_point
    from tpjb_rig.model.params import load_config

    def rel(speed, extra=()):
        op = bearing_operating_point(load_config(None, ["thd.enabled=false", *extra]), speed)
        return abs(op.K_pad_inertia[1, 1] - op.K[1, 1]) / op.K[1, 1]

    assert rel(14300.0) > rel(3000.0) > 0.0
    assert rel(14300.0, ["bearing.pad_inertia=1e-9"]) < 1e-6
