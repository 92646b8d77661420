"""Sample blocks: what the stepper hands to nodes and sweeps (fixed-rate samples + once-per-rev marks)."""
from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

BEARINGS = ("L", "R")  # left (drive end) and right journal bearing
# probe pairs of the rig, in ProbeBlock field order (<channel>_x, <channel>_y): journal L, journal R, disk
CHANNELS = ("journal_l", "journal_r", "disk")


@dataclass
class KeyphasorMarks:
    """States at the exact once-per-revolution shaft angle (Poincare section), from dense output."""

    t: np.ndarray            # (k,) s, time of the mark
    revolution: np.ndarray   # (k,) int, revolution index that starts at this mark
    speed_rpm: np.ndarray    # (k,)
    journal: np.ndarray      # (k, 2, 2) m, [bearing L/R, X/Y]
    journal_vel: np.ndarray  # (k, 2, 2) m/s
    disk: np.ndarray         # (k, 2) m, X/Y
    disk_vel: np.ndarray     # (k, 2) m/s

    @classmethod
    def empty(cls) -> "KeyphasorMarks":
        return cls(np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0),
                   np.zeros((0, 2, 2)), np.zeros((0, 2, 2)), np.zeros((0, 2)), np.zeros((0, 2)))

    def __len__(self) -> int:
        return len(self.t)


@dataclass
class SampleBlock:
    """n consecutive samples at a fixed rate; all SI (m, m/s, rad, N).

    Arrays indexed [sample, bearing(L=0, R=1), pad] where they are per pad.
    """

    t: np.ndarray             # (n,) s, sim time of each sample
    shaft_angle: np.ndarray   # (n,) rad in [0, 2 pi), from +X in the rotation direction; 0 = keyphasor
    revolution: np.ndarray    # (n,) int, completed keyphasor marks since start
    speed_rpm: np.ndarray     # (n,)
    unbalance: np.ndarray     # (n,) kg m
    journal: np.ndarray       # (n, 2, 2) m, [bearing, X/Y], relative to the bearing centre
    journal_vel: np.ndarray   # (n, 2, 2) m/s
    disk: np.ndarray          # (n, 2) m, X/Y
    disk_vel: np.ndarray      # (n, 2) m/s
    pad_tilt: np.ndarray      # (n, 2, n_pads) rad
    hydro_force: np.ndarray   # (n, 2, n_pads) N, resultant of the film pressure on each pad
    asperity_force: np.ndarray  # (n, 2, n_pads) N, resultant of the asperity contact pressure
    friction_force: np.ndarray  # (n, 2, n_pads) N, tangential (viscous + asperity) force on the journal
    h_min: np.ndarray         # (n, 2, n_pads) m, minimum nominal film thickness on each pad
    bearing_force: np.ndarray  # (n, 2, 2) N, total force of each bearing on its journal, X/Y
    keyphasor: KeyphasorMarks = field(default_factory=KeyphasorMarks.empty)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def contact(self) -> np.ndarray:
        """(n, 2, n_pads) bool ground truth: asperity contact on the pad."""
        return self.asperity_force > 0.0

    @staticmethod
    def concatenate(blocks: list["SampleBlock"]) -> "SampleBlock":
        """Join consecutive blocks (samples and keyphasor marks) into one."""
        if not blocks:
            raise ValueError("no blocks to concatenate")
        out = {}
        for f in fields(SampleBlock):
            if f.name == "keyphasor":
                continue
            out[f.name] = np.concatenate([getattr(b, f.name) for b in blocks], axis=0)
        kp = {}
        for f in fields(KeyphasorMarks):
            kp[f.name] = np.concatenate([getattr(b.keyphasor, f.name) for b in blocks], axis=0)
        return SampleBlock(**out, keyphasor=KeyphasorMarks(**kp))
