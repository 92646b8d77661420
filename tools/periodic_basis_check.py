"""Fixed modal basis (that of 3400 rpm, as in `continue speed --from 3400`) against each speed's own basis (docs/REPRODUCTION.md)."""
import sys, json, numpy as np
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tpjb_rig.model.system import RotorBearingSystem
from tpjb_rig.model.variational import rotor_problem
from tpjb_rig.analysis.periodic import shoot, orbit_summary
s = RotorBearingSystem.from_config()
out = {}
for rpm in (8000.0, 14000.0, 20000.0):
    row = {}
    for tag, basis in (("own", None), ("fixed3400", 3400.0)):
        prob = rotor_problem(s, rpm, 0.0346, basis_speed_rpm=basis)
        orb = shoot(prob, warmup_periods=30)
        sm = orbit_summary(prob, orb)
        mu = orb.floquet.multipliers
        row[tag] = {"journal_L_x_1x_um": sm["amplitude_1x_um"]["journal_L_x"], "disk_x_1x_um": sm["amplitude_1x_um"]["disk_x"],
                    "max_modulus": orb.floquet.max_modulus, "min_abs_mu_plus_1": float(np.min(np.abs(mu + 1))), "stable": orb.floquet.stable}
    row["rel_diff_journal"] = row["fixed3400"]["journal_L_x_1x_um"] / row["own"]["journal_L_x_1x_um"] - 1
    row["rel_diff_disk"] = row["fixed3400"]["disk_x_1x_um"] / row["own"]["disk_x_1x_um"] - 1
    out[rpm] = row
    print(rpm, json.dumps(row), flush=True)
