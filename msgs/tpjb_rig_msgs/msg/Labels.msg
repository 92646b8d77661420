# Ground truth of one block of the rig (/truth/labels, one per ProbeBlock): the scenario's state, the active
# faults and their severities, contact per bearing and at the seal, the regime of the exact (truth) motion.
# Never used by detectors; it is what a detector is scored against.
std_msgs/Header header          # stamp = first sample of the block (as the ProbeBlock it labels)
string scenario                 # scenario name ("" when none)
uint64 block                    # block index from the start of the run
uint32 n_samples
string speed_profile            # hold | ramp | run_up | coast_down | trip
float64 speed_target_rpm
float64 unbalance               # kg m
float64 unbalance_phase_deg
string[] fault_names            # one entry per active fault ...
string[] fault_bearings         # ... its bearing (L, R) or "disk"
float64[] fault_severities      # ... its severity, in ...
string[] fault_units            # ... this unit
bool contact_l                  # asperity contact on any pad of bearing L in the block
bool contact_r
float64 max_asperity_force_l    # N, largest total asperity force in the block
float64 max_asperity_force_r
bool seal_contact
float64 max_seal_force          # N
string regime                   # class of the truth Poincare points over the recent window (P1.., quasi-periodic, chaotic, unknown)
string events_json              # the scenario events applied at the start of this block (JSON list)
