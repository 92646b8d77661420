# A block of proximity-probe-like displacement samples at a fixed rate: journal L, journal R, disk.
# Global frame: X horizontal, Y vertical up, metres, relative to the bearing centre (disk: to the
# bearing-centre line). Rotation counter-clockwise (+X -> +Y).
std_msgs/Header header        # stamp = sim time of the first sample; frame_id = "rotor"
float64 sample_rate           # Hz
float64 speed_rpm             # shaft speed at the first sample
float64 shaft_angle           # rad, shaft angle at the first sample (0 = keyphasor mark)
uint64 revolution             # keyphasor marks counted before the first sample
# /rig/probes carries MEASURED signals (tpjb_rig/sensors): frame = "probe", the six arrays below are then the rack's
# calibrated displacement along each probe's own axis (towards the probe, m; calibration error, runout, noise,
# saturation and ADC included), with the probe geometry and chain below. /truth/probes carries the exact global
# X/Y (frame = "global"; the measured-only fields empty). shaft_angle is NaN on /rig/probes (a rack does not know it).
string frame                  # "probe" (measured) or "global" (truth)
string[] probe_names          # the six arrays' names, in field order
float32[] probe_angle_deg     # probe location from +X in the rotation direction (X probe, Y probe per plane)
float32[] sensitivity_v_per_m # nominal chain sensitivity used for the calibrated displacement
float32[] gap_voltage         # V at zero displacement (bearing centre)
float32[] journal_l_x_volts   # V, chain output per probe
float32[] journal_l_y_volts
float32[] journal_r_x_volts
float32[] journal_r_y_volts
float32[] disk_x_volts
float32[] disk_y_volts
uint32[] over_range           # samples of this block outside the chain's linear range, per probe
# measured-only arrays are float32 (ADC volts need no more): an empty float32[] needs no 8-byte alignment, so
# a truth block (these empty) serialises the same in Fast CDR and in strict readers (rosbags)
float64[] journal_l_x         # m
float64[] journal_l_y         # m
float64[] journal_r_x         # m
float64[] journal_r_y         # m
float64[] disk_x              # m
float64[] disk_y              # m
