"""nX tracking, slow-roll compensation, Bode/polar, centreline, orbits and cascade against analytic cases: a
Jeffcott rotor run up through its resonance (tests/cm_cases.py, integrated by scipy) and closed-form signals."""
import numpy as np
import pytest

from tests import cm_cases as jc
from tpjb_rig.analysis import vectors as v


@pytest.fixture(scope="module")
def runup():
    return jc.run_up(300.0, 3600.0, 60.0, 1000.0)


def _lag_diff(a, b):
    return (np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0


def test_phase_lag_is_the_shaft_angle_from_the_keyphasor_to_the_next_positive_peak():
    fs, f1, lag = 20000.0, 50.0, 220.0
    t = np.arange(int(0.2 * fs)) / fs
    t_marks = np.arange(1, 10) / f1
    x = 30e-6 * np.cos(2 * np.pi * f1 * t - np.radians(lag))
    tr = v.track_vectors(t, x, t_marks, np.arange(1, 10), orders=(1.0,))
    assert tr.amplitude_pp[:, 0] == pytest.approx(60e-6, rel=1e-6)
    assert tr.phase_lag_deg[:, 0] == pytest.approx(lag, abs=1e-6)
    # the same number read off the timebase: first positive peak after mark 3, as a fraction of a revolution
    sel = (t >= t_marks[3]) & (t < t_marks[4])
    t_peak = t[sel][np.argmax(x[sel])]
    assert 360.0 * (t_peak - t_marks[3]) * f1 == pytest.approx(lag, abs=360.0 * f1 / fs)


def test_one_x_per_revolution_tracks_a_jeffcott_run_up_through_its_resonance(runup):
    t, x, y, tm, rev, _ = jc.run_up(1200.0, 3600.0, 60.0, 1000.0, runout=False, dc=False)
    bx = v.bode(v.track_vectors(t, x, tm, rev, orders=(1.0, 2.0)))
    by = v.bode(v.track_vectors(t, y, tm, rev, orders=(1.0, 2.0)))
    assert len(bx.t) > 1000  # one point per revolution
    assert np.all(np.diff(bx.t) > 0) and set(np.unique(bx.direction)) == {1}
    amp, lag = jc.analytic_1x(bx.speed_rpm)
    assert np.max(np.abs(bx.amplitude_pp - amp)) < 0.04 * amp.max()
    assert np.max(np.abs(_lag_diff(bx.phase_lag_deg, lag))) < 4.0
    # Y is 90 deg behind X for forward (X -> Y) whirl
    assert np.max(np.abs(_lag_diff(by.phase_lag_deg, lag + 90.0))) < 4.0
    r = v.resonance(bx)
    assert r.peak_speed_rpm == pytest.approx(60.0 * jc.F_N, rel=0.01)
    assert r.lag_90_speed_rpm == pytest.approx(60.0 * jc.F_N, rel=0.01)
    assert r.peak_amplitude_pp == pytest.approx(jc.ME / (jc.ZETA * jc.M), rel=0.02)  # 2 x me/(2 zeta m)
    assert r.peak_phase_lag_deg == pytest.approx(90.0, abs=8.0)
    at_fn = np.interp(60.0 * jc.F_N, bx.speed_rpm, bx.phase_lag_unwrapped_deg)
    assert at_fn == pytest.approx(90.0, abs=4.0)


def test_slow_roll_compensation_subtracts_the_runout_vector(runup):
    t, x, y, tm, rev, _ = runup
    tr = v.track_vectors(t, x, tm, rev, orders=(1.0, 2.0))
    sr = v.slow_roll_vectors(tr, 400.0)
    runout = jc.RUNOUT_PP * np.exp(-1j * np.radians(jc.RUNOUT_LAG))
    assert abs(sr[0] - runout) < 0.05 * jc.RUNOUT_PP + abs(jc.analytic_1x(400.0)[0])
    comp = v.bode(v.compensate(tr, sr))
    raw = v.bode(tr)
    amp, lag = jc.analytic_1x(comp.speed_rpm)
    h = amp * np.exp(-1j * np.radians(lag))
    assert np.max(np.abs(comp.phasor - h)) < 0.04 * amp.max()
    low = comp.speed_rpm < 1000.0
    assert np.min(np.abs(raw.phasor[low] - h[low])) > 0.8 * jc.RUNOUT_PP  # uncompensated: off by the runout
    with pytest.raises(ValueError, match="slow-roll"):
        v.slow_roll_vectors(tr, 100.0)


def test_half_x_needs_two_revolutions_and_is_tracked_with_its_phase():
    fs, f1 = 10000.0, 50.0
    t = np.arange(int(0.5 * fs)) / fs
    th = 2 * np.pi * f1 * t
    x = 10e-6 * np.cos(th - 1.0) + 4e-6 * np.cos(0.5 * th - 0.3)
    tm, rev = np.arange(1, 25) / f1, np.arange(1, 25)
    with pytest.raises(ValueError, match="revolutions"):
        v.track_vectors(t, x, tm, rev, orders=(0.5, 1.0), revs=1)
    tr = v.track_vectors(t, x, tm, rev, orders=(0.5, 1.0, 2.0))
    assert v.min_revolutions((0.5, 1.0, 2.0)) == 2
    assert tr.amplitude_pp[:, 0] == pytest.approx(8e-6, rel=1e-6)
    assert tr.amplitude_pp[:, 1] == pytest.approx(20e-6, rel=1e-6)
    assert tr.amplitude_pp[:, 2] == pytest.approx(0.0, abs=1e-12)
    # referenced to the global revolution count: windows opening on odd marks see the 1/2X half a turn later
    assert np.all(np.isclose(tr.phase_lag_deg[:, 0], np.degrees(0.3)) | np.isclose(tr.phase_lag_deg[:, 0],
                                                                                    np.degrees(0.3) + 180.0))
    assert tr.direct_pp == pytest.approx(np.full(len(tr), tr.direct_pp[0]), rel=0.02)


def test_a_lost_keyphasor_mark_skips_its_windows_only():
    fs, f1 = 5000.0, 50.0
    t = np.arange(int(0.4 * fs)) / fs
    x = 1e-6 * np.cos(2 * np.pi * f1 * t)
    tm, rev = np.arange(1, 20) / f1, np.arange(1, 20)
    keep = rev != 8
    tr = v.track_vectors(t, x, tm[keep], rev[keep], orders=(1.0,))
    assert len(tr) == 16 and 7 not in tr.revolution and 8 not in tr.revolution
    assert np.abs(_lag_diff(tr.phase_lag_deg[:, 0], 0.0)).max() < 1e-6


def test_centreline_gives_position_eccentricity_and_attitude_in_the_clearance_circle(runup):
    t, x, y, tm, rev, _ = runup
    tx = v.track_vectors(t, x, tm, rev, orders=(1.0,))
    ty = v.track_vectors(t, y, tm, rev, orders=(1.0,))
    cl = v.centreline(tx.t, tx.speed_rpm, tx.dc, ty.dc, clearance=98e-6)
    assert cl.x == pytest.approx(np.full(len(cl.x), jc.DC[0]), abs=0.2e-6)
    assert cl.y == pytest.approx(np.full(len(cl.y), jc.DC[1]), abs=0.2e-6)
    assert np.median(cl.eccentricity_ratio) == pytest.approx(np.hypot(*jc.DC) / 98e-6, rel=1e-3)
    # (10, -40) um is 14.04 deg from the downward load line, counter-clockwise (the rotation direction)
    assert np.median(cl.attitude_deg) == pytest.approx(np.degrees(np.arctan2(10, 40)), abs=0.05)
    cw = v.centreline(tx.t, tx.speed_rpm, tx.dc, ty.dc, clearance=98e-6, rotation="cw")
    assert np.median(cw.attitude_deg) == pytest.approx(360.0 - np.degrees(np.arctan2(10, 40)), abs=0.05)
    assert v.origin_from_rest(0.0, 0.0, 98e-6) == pytest.approx((0.0, 98e-6))


def test_one_x_filtered_orbit_is_the_ellipse_of_the_two_phasors_with_the_keyphasor_dot():
    px, py = 40e-6 * np.exp(-1j * np.radians(30)), 20e-6 * np.exp(-1j * np.radians(120))
    x, y, kp = v.filtered_orbit(px, py)
    assert x.max() - x.min() == pytest.approx(40e-6, rel=1e-3) and y.max() - y.min() == pytest.approx(20e-6, rel=1e-3)
    assert kp == pytest.approx((20e-6 * np.cos(np.radians(30)), 10e-6 * np.cos(np.radians(120))))
    fs, f1 = 10000.0, 50.0
    t = np.arange(int(0.2 * fs)) / fs
    th = 2 * np.pi * f1 * t
    ox, oy, kx, ky = v.direct_orbit(t, 5e-6 + 1e-5 * np.cos(th), 1e-5 * np.sin(th), np.arange(1, 10) / f1,
                                    np.arange(1, 10), revs=3)
    assert abs(ox.mean()) < 1e-7 and kx == pytest.approx(np.full(4, 1e-5), rel=3e-3) and len(kx) == 4


def test_cascade_rows_peak_at_the_running_speed_in_hz_and_at_order_one(runup):
    t, x, y, tm, rev, _ = jc.run_up(1200.0, 3600.0, 60.0, 1000.0, runout=False, dc=False)
    c = v.cascade(t, x, 1000.0, tm, n_fft=1000)
    assert len(c.t) == len(t) // 1000 and np.all(np.diff(c.speed_rpm) > 0)
    peak_hz = c.f[np.argmax(c.amplitude, axis=1)]
    assert peak_hz == pytest.approx(c.speed_rpm / 60.0, abs=1.5)
    assert v.orders_axis(peak_hz, 1.0)[0] == pytest.approx(peak_hz[0] * 60.0)
    order_of_peak = v.orders_axis(peak_hz, c.speed_rpm)
    assert order_of_peak == pytest.approx(np.ones(len(order_of_peak)), abs=0.05)
    with pytest.raises(ValueError):
        v.orders_axis(c.f, 0.0)


def test_a_coast_down_is_marked_as_such_and_shows_the_same_resonance():
    t, x, y, tm, rev, _ = jc.run_up(3600.0, 1200.0, -60.0, 1000.0, runout=False, dc=False, hold_s=2.0)
    b = v.bode(v.track_vectors(t, x, tm, rev, orders=(1.0,)))
    ramp = b.t < 38.0
    assert set(b.direction[ramp & (b.t > 1.0)]) == {-1} and set(b.direction[b.t > 41.0]) == {0}
    amp, lag = jc.analytic_1x(b.speed_rpm)
    settled = b.t > 1.0  # the integration starts at rest at 3600 rpm: a free vibration decays first
    assert np.max(np.abs(b.amplitude_pp - amp)[settled]) < 0.04 * amp.max()
    assert np.max(np.abs(_lag_diff(b.phase_lag_deg, lag))[settled]) < 4.0
    assert v.resonance(b).peak_speed_rpm == pytest.approx(60.0 * jc.F_N, rel=0.01)
