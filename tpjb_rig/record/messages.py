"""Encode and decode of every rig message, side by side (tpjb_rig_msgs, /clock, /diagnostics).

Encoders: model/analysis results -> messages (float64[] fields as `array('d')` via one buffer copy,
ros2-stack.md 5.8). Decoders: a message -> numpy arrays and plain values; they accept both rclpy messages and the
objects mcap_ros2 decodes from a recording (same field names), so the live nodes, the rerun logger and the
offline readers share them. Message classes are imported on first use: decoding needs no built interfaces.
"""
from __future__ import annotations

import importlib
import math
from array import array
from functools import lru_cache

import numpy as np

from ..model.blocks import BEARINGS, CHANNELS, SampleBlock


@lru_cache(maxsize=None)
def msg_class(type_name: str):
    """Message class of "pkg/msg/Type" (rosidl_runtime_py is not in the wheels)."""
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


# ------------------------------------------------------------------------------------- fields, time
def f64(a) -> array:
    """array('d') of a numpy array via one buffer copy."""
    return array("d", np.ascontiguousarray(a, dtype="<f8").tobytes())


def as_f64(values) -> np.ndarray:
    """A float64[] field (array('d') without a copy, list or ndarray) as a float64 ndarray."""
    if isinstance(values, array) and values.typecode == "d":
        return np.frombuffer(values, dtype="<f8")
    return np.asarray(values, dtype=np.float64)


def time_msg(t: float):
    """builtin_interfaces/Time of t seconds (nanosecond rounding never yields nanosec = 1e9)."""
    ns = int(round(t * 1e9))
    return msg_class("builtin_interfaces/msg/Time")(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds(stamp) -> float:
    """Seconds of a builtin_interfaces/Time."""
    return float(stamp.sec) + 1.0e-9 * float(stamp.nanosec)


def clock_msg(t: float):
    """/clock at sim time t."""
    return msg_class("rosgraph_msgs/msg/Clock")(clock=time_msg(t))


# ----------------------------------------------------------------------------------------- ProbeBlock
def probe_block_msg(blk: SampleBlock, sample_rate: float, t_offset: float = 0.0, rev_offset: int = 0):
    """Exact probe displacement block (/truth/probes): journals L/R and disk, global X/Y, stamp = first sample."""
    msg = msg_class("tpjb_rig_msgs/msg/ProbeBlock")()
    msg.header.stamp = time_msg(t_offset + float(blk.t[0]))
    msg.header.frame_id = "rotor"
    msg.sample_rate = float(sample_rate)
    msg.speed_rpm = float(blk.speed_rpm[0])
    msg.shaft_angle = float(blk.shaft_angle[0])
    msg.revolution = int(blk.revolution[0]) + rev_offset
    msg.journal_l_x, msg.journal_l_y = f64(blk.journal[:, 0, 0]), f64(blk.journal[:, 0, 1])
    msg.journal_r_x, msg.journal_r_y = f64(blk.journal[:, 1, 0]), f64(blk.journal[:, 1, 1])
    msg.disk_x, msg.disk_y = f64(blk.disk[:, 0]), f64(blk.disk[:, 1])
    msg.frame = "global"
    return msg


def measured_probe_msg(m, speed_rpm: float, revolution: int):
    """Measured probe block (/rig/probes) of a sensors.MeasuredBlock: calibrated displacement along each probe's
    axis (m), volts, the probe geometry; speed from the rig's tachometer, no shaft angle (NaN)."""
    msg = msg_class("tpjb_rig_msgs/msg/ProbeBlock")()
    msg.header.stamp = time_msg(float(m.t[0]))
    msg.header.frame_id = "probes"
    msg.sample_rate, msg.speed_rpm = float(m.sample_rate), float(speed_rpm)
    msg.shaft_angle, msg.revolution = float("nan"), int(revolution)
    for j, name in enumerate(m.probe_names):
        setattr(msg, name, f64(m.um[:, j] * 1e-6))
        setattr(msg, f"{name}_volts", f64(m.volts[:, j]))
    msg.frame = "probe"
    msg.probe_names = list(m.probe_names)
    msg.probe_angle_deg = f64(np.degrees(m.probe_angle))
    msg.sensitivity_v_per_m = f64(m.sensitivity)
    msg.gap_voltage = f64(m.gap_voltage)
    msg.over_range = array("I", np.asarray(m.over_range.sum(axis=0), dtype="<u4").tobytes())
    return msg


def probe_columns(msg) -> dict[str, np.ndarray]:
    """"<channel>_x"/"<channel>_y" -> float64 global X/Y displacement of a ProbeBlock (m).

    A measured block (frame "probe") is turned from its two probe axes per plane to global X/Y with the probe
    angles the message itself declares (what a rack's orbit "rotation to true view" does); a truth block is
    returned as is (views, no copy, for array('d') fields)."""
    raw = {f"{c}_{a}": as_f64(getattr(msg, f"{c}_{a}")) for c in CHANNELS for a in "xy"}
    if getattr(msg, "frame", "") != "probe":
        return raw
    names = list(msg.probe_names)
    ang = np.radians(as_f64(msg.probe_angle_deg))
    out = {}
    for c in CHANNELS:
        a1, a2 = ang[names.index(f"{c}_x")], ang[names.index(f"{c}_y")]
        det = math.sin(a2 - a1)
        if abs(det) < 1e-6:
            raise ValueError(f"ProbeBlock: the {c} probes at {math.degrees(a1):g} and {math.degrees(a2):g} deg "
                             "are parallel; no orbit can be formed")
        r1, r2 = raw[f"{c}_x"], raw[f"{c}_y"]
        # r_k = cos(a_k) X + sin(a_k) Y  ->  X, Y
        out[f"{c}_x"] = (math.sin(a2) * r1 - math.sin(a1) * r2) / det
        out[f"{c}_y"] = (-math.cos(a2) * r1 + math.cos(a1) * r2) / det
    return out


def probe_volts(msg) -> dict[str, np.ndarray]:
    """"<probe>" -> V of a measured ProbeBlock ({} for a truth block)."""
    if getattr(msg, "frame", "") != "probe":
        return {}
    return {n: as_f64(getattr(msg, f"{n}_volts")) for n in msg.probe_names}


def measured_keyphasor_msg(m, t_block: float, speed_rpm_at_marks):
    """Detected once-per-turn marks of the keyphasor probe in this block (/rig/keyphasor), or None if none."""
    if len(m.keyphasor_marks) == 0:
        return None
    msg = msg_class("tpjb_rig_msgs/msg/Keyphasor")()
    msg.header.stamp = time_msg(t_block)
    msg.header.frame_id = "keyphasor"
    msg.marks = [time_msg(float(t)) for t in m.keyphasor_marks]
    msg.revolution = array("Q", np.asarray(m.keyphasor_index, dtype="<u8").tobytes())
    msg.speed_rpm = f64(speed_rpm_at_marks)
    return msg


def housing_msg(m):
    """/rig/housing: casing velocity (mm/s) of both bearings from a sensors.MeasuredBlock."""
    msg = msg_class("tpjb_rig_msgs/msg/HousingVelocity")()
    msg.header.stamp = time_msg(float(m.t[0]))
    msg.header.frame_id = "housing"
    msg.sample_rate = float(m.sample_rate)
    hv = m.housing_velocity
    msg.l_x, msg.l_y, msg.r_x, msg.r_y = f64(hv[:, 0, 0]), f64(hv[:, 0, 1]), f64(hv[:, 1, 0]), f64(hv[:, 1, 1])
    return msg


def housing_fields(msg) -> dict:
    """/rig/housing as {t, sample_rate, l_x, l_y, r_x, r_y} (mm/s arrays)."""
    return {"t": seconds(msg.header.stamp), "sample_rate": float(msg.sample_rate),
            **{k: as_f64(getattr(msg, k)) for k in ("l_x", "l_y", "r_x", "r_y")}}


# ------------------------------------------------------------------------------------------ Keyphasor
def keyphasor_msg(blk: SampleBlock, t_offset: float = 0.0, rev_offset: int = 0):
    """Once-per-rev marks inside the block, or None when the block holds none."""
    kp = blk.keyphasor
    if len(kp) == 0:
        return None
    msg = msg_class("tpjb_rig_msgs/msg/Keyphasor")()
    msg.header.stamp = time_msg(t_offset + float(blk.t[0]))
    msg.header.frame_id = "rotor"
    msg.marks = [time_msg(t_offset + float(t)) for t in kp.t]
    msg.revolution = array("Q", (np.asarray(kp.revolution, dtype=np.int64) + rev_offset).astype("<u8").tobytes())
    msg.speed_rpm = f64(kp.speed_rpm)
    return msg


def keyphasor_arrays(msg) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, revolution, speed_rpm) of a Keyphasor message."""
    return (np.array([seconds(m) for m in msg.marks], dtype=float), np.asarray(msg.revolution, dtype=np.int64),
            np.asarray(msg.speed_rpm, dtype=float))


# --------------------------------------------------------------------------------------- BearingState
def bearing_state_msg(blk: SampleBlock, bearing: int, t_offset: float = 0.0):
    """Ground truth of one bearing over the block: per-pad tilt (last), h_min (min), forces (mean, max), contact."""
    msg = msg_class("tpjb_rig_msgs/msg/BearingState")()
    msg.header.stamp = time_msg(t_offset + float(blk.t[0]))
    msg.header.frame_id = f"bearing_{BEARINGS[bearing]}"
    msg.bearing = BEARINGS[bearing]
    msg.n_samples = len(blk)
    hydro = blk.hydro_force[:, bearing, :]
    asperity = blk.asperity_force[:, bearing, :]
    friction = blk.friction_force[:, bearing, :]
    msg.pad_tilt = f64(blk.pad_tilt[-1, bearing, :])
    msg.h_min = f64(blk.h_min[:, bearing, :].min(axis=0))
    msg.hydro_force = f64(hydro.mean(axis=0))
    msg.asperity_force = f64(asperity.mean(axis=0))
    msg.asperity_force_max = f64(asperity.max(axis=0))
    msg.friction_force = f64(friction.mean(axis=0))
    msg.contact = [bool(c) for c in (asperity > 0.0).any(axis=0)]
    fx, fy = blk.bearing_force[:, bearing, :].mean(axis=0)
    msg.force_x, msg.force_y = float(fx), float(fy)
    msg.hydro_force_total = float(hydro.sum(axis=1).mean())
    msg.asperity_force_total = float(asperity.sum(axis=1).mean())
    msg.friction_force_total = float(friction.sum(axis=1).mean())
    return msg


def bearing_state_fields(msg) -> dict:
    """A BearingState as plain values: t, bearing, n_samples, per-pad arrays, contact (bool array), totals."""
    out = {"t": seconds(msg.header.stamp), "bearing": str(msg.bearing), "n_samples": int(msg.n_samples),
           "contact": np.asarray(list(msg.contact), dtype=bool)}
    for k in ("pad_tilt", "h_min", "hydro_force", "asperity_force", "asperity_force_max", "friction_force"):
        out[k] = as_f64(getattr(msg, k))
    for k in ("force_x", "force_y", "hydro_force_total", "asperity_force_total", "friction_force_total"):
        out[k] = float(getattr(msg, k))
    return out


# ------------------------------------------------------------------------------------------ RigStatus
def rig_status_msg(t: float, speed_rpm: float, setpoint_rpm: float, unbalance: float, rtf: float,
                   rtf_target: float, blocks: int, samples: int, surface: str, state: str):
    """Simulator status at sim time t."""
    msg = msg_class("tpjb_rig_msgs/msg/RigStatus")()
    msg.header.stamp = time_msg(t)
    msg.header.frame_id = "rotor"
    msg.speed_rpm, msg.speed_setpoint_rpm, msg.unbalance = float(speed_rpm), float(setpoint_rpm), float(unbalance)
    msg.sim_time, msg.real_time_factor, msg.real_time_factor_target = float(t), float(rtf), float(rtf_target)
    msg.blocks_published, msg.samples_published = int(blocks), int(samples)
    msg.surface, msg.state = surface, state
    return msg


RIG_STATUS_FIELDS = ("speed_rpm", "speed_setpoint_rpm", "unbalance", "sim_time", "real_time_factor",
                     "real_time_factor_target", "blocks_published", "samples_published", "surface", "state")


def rig_status_fields(msg) -> dict:
    """A RigStatus as plain values (the keyword names of `rig_status_msg` are its field names)."""
    return {"t": seconds(msg.header.stamp), **{k: getattr(msg, k) for k in RIG_STATUS_FIELDS}}


# ------------------------------------------------------------------------------------------- Spectrum
def spectrum_msg(channel: str, t_end: float, sample_rate: float, n_fft: int, ps):
    """Spectrum message of one analysis.spectra.PairSpectrum."""
    msg = msg_class("tpjb_rig_msgs/msg/Spectrum")()
    msg.header.stamp = time_msg(t_end)
    msg.header.frame_id = "rotor"
    msg.channel, msg.speed_rpm, msg.sample_rate = channel, float(ps.speed_rpm), float(sample_rate)
    msg.n_fft, msg.df = int(n_fft), float(ps.f[1])
    msg.magnitude_x, msg.magnitude_y = f64(ps.magnitude_x), f64(ps.magnitude_y)
    msg.orders = f64(ps.nx_x.orders)
    msg.amplitude_x, msg.phase_x_deg = f64(ps.nx_x.amplitude), f64(ps.nx_x.phase_deg)
    msg.amplitude_y, msg.phase_y_deg = f64(ps.nx_y.amplitude), f64(ps.nx_y.phase_deg)
    msg.subsync_x, msg.subsync_y = float(ps.subsync_x), float(ps.subsync_y)
    msg.full_forward, msg.full_reverse = f64(ps.full_forward), f64(ps.full_reverse)
    return msg


SPECTRUM_ARRAYS = ("magnitude_x", "magnitude_y", "orders", "amplitude_x", "phase_x_deg", "amplitude_y",
                   "phase_y_deg", "full_forward", "full_reverse")


def spectrum_fields(msg) -> dict:
    """A Spectrum as plain values: t, channel, speed_rpm, sample_rate, n_fft, df, the arrays, subsync_x/y."""
    out = {"t": seconds(msg.header.stamp), "channel": str(msg.channel), "speed_rpm": float(msg.speed_rpm),
           "sample_rate": float(msg.sample_rate), "n_fft": int(msg.n_fft), "df": float(msg.df),
           "subsync_x": float(msg.subsync_x), "subsync_y": float(msg.subsync_y)}
    out.update({k: as_f64(getattr(msg, k)) for k in SPECTRUM_ARRAYS})
    return out


# ---------------------------------------------------------------------------------------- PoincareSet
def poincare_msg(update):
    """PoincareSet message of one analysis.classify.PoincareUpdate."""
    msg = msg_class("tpjb_rig_msgs/msg/PoincareSet")()
    msg.header.stamp = time_msg(update.t_newest)
    msg.header.frame_id = "rotor"
    msg.channel, msg.speed_rpm = update.channel, float(update.speed_rpm)
    msg.x, msg.y = f64(update.points[:, 0]), f64(update.points[:, 1])
    c = update.classification
    msg.period, msg.regime = int(c.period), c.regime
    msg.k_01 = float(c.k_01) if math.isfinite(c.k_01) else float("nan")
    return msg


def poincare_fields(msg) -> dict:
    """A PoincareSet as plain values: t, channel, speed_rpm, x, y, period, regime, k_01."""
    return {"t": seconds(msg.header.stamp), "channel": str(msg.channel), "speed_rpm": float(msg.speed_rpm),
            "x": as_f64(msg.x), "y": as_f64(msg.y), "period": int(msg.period), "regime": str(msg.regime),
            "k_01": float(msg.k_01)}


# ------------------------------------------------------------------------------------------ RubStatus
def rub_status_msg(result):
    """RubStatus message of one analysis.rub.RubResult."""
    msg = msg_class("tpjb_rig_msgs/msg/RubStatus")()
    msg.header.stamp = time_msg(result.t_end)
    msg.header.frame_id = "rotor"
    msg.score, msg.rub, msg.flags = float(result.score), bool(result.rub), list(result.flags)
    msg.feature_names = list(result.features)
    msg.feature_values = f64(list(result.features.values()))
    return msg


def rub_status_fields(msg) -> dict:
    """A RubStatus as plain values: t, score, rub, flags, features (name -> value)."""
    return {"t": seconds(msg.header.stamp), "score": float(msg.score), "rub": bool(msg.rub),
            "flags": [str(f) for f in msg.flags],
            "features": dict(zip([str(n) for n in msg.feature_names], as_f64(msg.feature_values).tolist()))}


# ---------------------------------------------------------------------------------------- diagnostics
DIAGNOSTIC_OK, DIAGNOSTIC_WARN, DIAGNOSTIC_ERROR, DIAGNOSTIC_STALE = 0, 1, 2, 3   # diagnostic_msgs levels


def diagnostics_msg(t: float, name: str, level: int, message: str, values: dict[str, str], hardware_id: str = "rotor"):
    """/diagnostics: a DiagnosticArray holding one status."""
    DiagnosticArray = msg_class("diagnostic_msgs/msg/DiagnosticArray")
    DiagnosticStatus = msg_class("diagnostic_msgs/msg/DiagnosticStatus")
    KeyValue = msg_class("diagnostic_msgs/msg/KeyValue")
    arr = DiagnosticArray()
    arr.header.stamp = time_msg(t)
    arr.status = [DiagnosticStatus(level=bytes([level]), name=name, message=message, hardware_id=hardware_id,
                                   values=[KeyValue(key=k, value=v) for k, v in values.items()])]
    return arr


def diagnostic_level(status) -> int:
    """DiagnosticStatus.level as an int (rclpy gives bytes, mcap_ros2 an int)."""
    lv = status.level
    return int.from_bytes(lv, "little") if isinstance(lv, (bytes, bytearray)) else int(lv)


def diagnostics_fields(msg) -> list[dict]:
    """A DiagnosticArray as a list of {t, level, name, message, hardware_id, values}."""
    t = seconds(msg.header.stamp)
    return [{"t": t, "level": diagnostic_level(s), "name": str(s.name), "message": str(s.message),
             "hardware_id": str(s.hardware_id), "values": {str(kv.key): str(kv.value) for kv in s.values}}
            for s in msg.status]


# --------------------------------------------------------------------------------------------- Labels
def labels_msg(labels, n_samples: int, regime: str = "unknown"):
    """/truth/labels of one block from a model.scenario.BlockLabels (stamp = the block's first sample)."""
    import json as _json
    msg = msg_class("tpjb_rig_msgs/msg/Labels")()
    msg.header.stamp = time_msg(labels.t_start)
    msg.header.frame_id = "rotor"
    msg.scenario, msg.block, msg.n_samples = labels.scenario, int(labels.block), int(n_samples)
    msg.speed_profile, msg.speed_target_rpm = labels.speed_profile, float(labels.speed_target_rpm)
    msg.unbalance, msg.unbalance_phase_deg = float(labels.unbalance), float(labels.unbalance_phase_deg)
    msg.fault_names = [str(f["name"]) for f in labels.faults]
    msg.fault_bearings = [str(f.get("bearing", "")) for f in labels.faults]
    msg.fault_severities = f64([float(f["severity"]) for f in labels.faults])
    msg.fault_units = [str(f.get("unit", "")) for f in labels.faults]
    msg.contact_l, msg.contact_r = bool(labels.contact[0]), bool(labels.contact[1])
    msg.max_asperity_force_l, msg.max_asperity_force_r = (float(labels.max_asperity_force[0]),
                                                          float(labels.max_asperity_force[1]))
    msg.seal_contact, msg.max_seal_force = bool(labels.seal_contact), float(labels.max_seal_force)
    msg.regime = str(regime)
    msg.events_json = _json.dumps(labels.events, sort_keys=True, default=str)
    return msg


def labels_fields(msg) -> dict:
    """A Labels message as plain values (faults as a list of {name, bearing, severity, unit})."""
    import json as _json
    sev = as_f64(msg.fault_severities)
    return {"t": seconds(msg.header.stamp), "scenario": str(msg.scenario), "block": int(msg.block),
            "n_samples": int(msg.n_samples), "speed_profile": str(msg.speed_profile),
            "speed_target_rpm": float(msg.speed_target_rpm), "unbalance": float(msg.unbalance),
            "unbalance_phase_deg": float(msg.unbalance_phase_deg),
            "faults": [{"name": str(n), "bearing": str(b), "severity": float(s), "unit": str(u)}
                       for n, b, s, u in zip(msg.fault_names, msg.fault_bearings, sev, msg.fault_units)],
            "contact": (bool(msg.contact_l), bool(msg.contact_r)),
            "max_asperity_force": (float(msg.max_asperity_force_l), float(msg.max_asperity_force_r)),
            "seal_contact": bool(msg.seal_contact), "max_seal_force": float(msg.max_seal_force),
            "regime": str(msg.regime), "events": _json.loads(msg.events_json or "[]")}
