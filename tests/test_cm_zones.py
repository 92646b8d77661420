"""Zone criteria, delayed alarms and the streaming evaluator against hand-computed cases."""
import numpy as np
import pytest

from tpjb_rig.analysis import zones as z
from tpjb_rig.errors import ConfigError
from tpjb_rig.model.params import MonitoringConfig, load_config


def test_iso7919_3_boundaries_at_3600_and_3000_rpm():
    assert z.iso7919_3_boundaries_um(3600.0) == pytest.approx([80.0, 150.0, 220.0])
    assert z.iso7919_3_boundaries_um(3000.0) == pytest.approx([87.64, 164.32, 241.0], abs=0.01)
    assert z.ShaftCriterion().boundaries_m(3600.0) == pytest.approx([80e-6, 150e-6, 220e-6])
    # below the 1000 r/min scope the formula is held at 1000 r/min (152 / 285 / 417 um), not extrapolated
    assert z.ShaftCriterion().boundaries_m(300.0) == pytest.approx(z.iso7919_3_boundaries_um(1000.0) * 1e-6)
    assert z.ShaftCriterion(rated_speed_rpm=3600.0).boundaries_m(10000.0) == pytest.approx([80e-6, 150e-6, 220e-6])
    assert z.ShaftCriterion("user", table_um=(10, 20, 30)).boundaries_m(None) == pytest.approx([1e-5, 2e-5, 3e-5])


def test_zone_letters_with_a_level_on_a_boundary_in_the_lower_zone():
    b = (80.0, 150.0, 220.0)
    assert [z.zone_of(v, b) for v in (0.0, 80.0, 80.1, 150.0, 151.0, 220.0, 221.0)] == list("AABBCCD")
    with pytest.raises(ValueError):
        z.zone_of(-1.0, b)


def test_housing_velocity_table_and_a_user_table():
    h = z.HousingCriterion()
    assert h.boundaries_mm_s == (1.4, 2.8, 4.5)
    assert [h.zone(v) for v in (1.0, 2.0, 3.0, 5.0)] == list("ABCD")
    assert z.HousingCriterion(housing_class="group1_flexible").zone(7.0) == "B"
    assert z.HousingCriterion("user", table_mm_s=(0.5, 1.0, 2.0)).zone(1.5) == "C"


def test_velocity_rms_of_a_sine_is_omega_a_over_root_two():
    fs, f = 10000.0, 60.0
    t = np.arange(int(fs)) / fs
    x = 20e-6 * np.sin(2 * np.pi * f * t)
    assert z.velocity_rms(x, fs) == pytest.approx(2 * np.pi * f * 20e-6 / np.sqrt(2), rel=1e-3)
    assert z.velocity_rms(x, fs, f_lo=100.0) < 1e-3 * z.velocity_rms(x, fs)


def test_a_level_above_the_setpoint_for_less_than_the_delay_raises_nothing():
    a = z.DelayedAlarm(delay_s=1.0, hysteresis=0.1)
    ts = np.arange(0.0, 0.95, 0.05)
    assert not any(a.update(t, 2.0, 1.0) for t in ts)    # 0.9 s above
    assert not a.update(1.0, 0.5, 1.0)                    # back below: the delay restarts
    assert not a.update(1.5, 2.0, 1.0) and not a.update(2.45, 2.0, 1.0)
    assert a.update(2.5, 2.0, 1.0) and a.raised_at == 2.5  # 1.0 s above since 1.5
    assert a.update(2.6, 0.95, 1.0)                        # inside the hysteresis band: still active
    assert not a.update(2.7, 0.89, 1.0)                    # below 0.9 x setpoint: cleared
    assert not a.update(2.8, 2.0, 1.0)                     # a new exceedance waits the delay again
    z0 = z.DelayedAlarm(delay_s=0.0, hysteresis=0.0)
    assert not z0.update(0.0, 1.0, 1.0) and z0.update(0.0, 1.0001, 1.0)  # equal is not above


def blocks(pp_x, pp_y, seconds, t0=0.0, fs=2000.0, rpm=3600.0, n=200):
    """Probe blocks of 1X sines with the given pk-pk (m) on every channel's X and Y."""
    t = t0 + np.arange(int(seconds * fs)) / fs
    th = 2 * np.pi * rpm / 60.0 * t
    cols = {}
    for ch in ("journal_l", "journal_r", "disk"):
        cols[f"{ch}_x"] = 0.5 * pp_x * np.cos(th) + 30e-6
        cols[f"{ch}_y"] = 0.5 * pp_y * np.sin(th) - 50e-6
    for i in range(0, len(t), n):
        yield t[i], fs, {k: c[i:i + n] for k, c in cols.items()}


def run(ev, *segments):
    out, t0 = [], 0.0
    for pp_x, pp_y, secs in segments:
        for t_first, fs, c in blocks(pp_x, pp_y, secs, t0):
            out.append(ev.add_block(t_first, fs, c, 3600.0))
        t0 += secs
    return out


def test_evaluator_zones_and_alarm_after_the_delay_at_3600_rpm():
    ev = z.ZoneEvaluator(MonitoringConfig(), channels=("journal_l", "disk"))
    hist = run(ev, (100e-6, 60e-6, 2.0), (160e-6, 60e-6, 0.8), (100e-6, 60e-6, 0.5), (160e-6, 60e-6, 1.5))
    first = hist[5][0]
    assert first.zone == "B" and first.level_pp == pytest.approx(100e-6, rel=0.01)
    assert first.alert_setpoint_pp == pytest.approx(150e-6) and first.danger_setpoint_pp == pytest.approx(220e-6)
    # 160 um (zone C) from 2.0 s: evaluated above 150 um at the block ends 2.1 .. 2.9 s (the 0.2 s window keeps
    # the peak until 3.0 s): 0.8 s < 1 s delay, no alert. Again from 3.3 s: above at 3.4 s, alert at 4.4 s
    alerts = [s[0].t for s in hist if s[0].alert]
    zone_c = [s[0].t for s in hist if s[0].zone == "C"]
    assert min(zone_c) == pytest.approx(2.1) and max(t for t in zone_c if t < 3.3) == pytest.approx(2.9)
    assert min(alerts) == pytest.approx(4.4)
    assert not any(s[0].danger for s in hist)
    level, msg, values = z.diagnostic_status(hist[-1])
    assert level == z.LEVEL_WARN and "alert journal_l" in msg and values["journal_l.zone"] == "C"
    assert values["boundaries_um"] == "80.0 / 150.0 / 220.0"
    assert z.diagnostic_status(hist[5])[0] == z.LEVEL_OK


def test_two_out_of_two_voting_needs_both_probes_of_the_plane():
    one = z.ZoneEvaluator(MonitoringConfig(alert_um=120.0, alert_delay_s=0.5), channels=("journal_l",))
    two = z.ZoneEvaluator(MonitoringConfig(alert_um=120.0, alert_delay_s=0.5, voting="2oo2"), channels=("journal_l",))
    h1 = run(one, (200e-6, 60e-6, 2.0))
    h2 = run(two, (200e-6, 60e-6, 2.0))
    assert h1[-1][0].alert and not h2[-1][0].alert
    h2 = run(two, (200e-6, 200e-6, 2.0))
    assert h2[-1][0].alert and h2[-1][0].alert_setpoint_pp == pytest.approx(120e-6)


def test_danger_raises_the_diagnostic_to_error():
    ev = z.ZoneEvaluator(MonitoringConfig(danger_delay_s=0.2, alert_delay_s=0.2), channels=("disk",))
    hist = run(ev, (250e-6, 50e-6, 1.0))
    assert hist[-1][0].zone == "D" and hist[-1][0].danger and z.diagnostic_status(hist[-1])[0] == z.LEVEL_ERROR


def test_monitoring_section_is_validated_and_selects_the_criterion():
    cfg = load_config(None, ["monitoring.shaft_criterion=user", "monitoring.shaft_zones_um=[10, 20, 30]"])
    shaft, housing = z.criteria(cfg.monitoring)
    assert shaft.boundaries_m(3600.0) == pytest.approx([1e-5, 2e-5, 3e-5]) and housing.name == "iso20816-3"
    for bad, key in ((["monitoring.shaft_criterion=api"], "shaft_criterion"),
                     (["monitoring.housing_zones_mm_s=[3, 2, 1]"], "housing_zones_mm_s"),
                     (["monitoring.alert_um=200", "monitoring.danger_um=100"], "alert_um"),
                     (["monitoring.hysteresis=0.7"], "hysteresis"),
                     (["monitoring.voting=3oo2"], "voting")):
        with pytest.raises(ConfigError, match=key):
            load_config(None, bad)


@pytest.mark.ros
def test_the_evaluator_status_becomes_a_diagnostics_message():
    from tpjb_rig.record.messages import diagnostics_fields, diagnostics_msg
    ev = z.ZoneEvaluator(MonitoringConfig(alert_delay_s=0.2), channels=("journal_l", "journal_r"))
    hist = run(ev, (160e-6, 60e-6, 1.0))
    level, message, values = z.diagnostic_status(hist[-1])
    out = diagnostics_fields(diagnostics_msg(hist[-1][0].t, "zones", level, message, values))[0]
    assert out["level"] == z.LEVEL_WARN and out["name"] == "zones" and out["values"]["journal_r.alert"] == "true"
    assert float(out["values"]["journal_l.direct_pp_um"]) == pytest.approx(160.0, rel=0.01)
