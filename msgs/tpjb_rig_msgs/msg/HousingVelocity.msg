# Bearing-housing casing velocity from the velocity transducers (tpjb_rig/sensors/housing.py), mm/s, per sample.
std_msgs/Header header        # stamp = sim time of the first sample
float64 sample_rate           # Hz
float64[] l_x                 # mm/s, bearing L housing, horizontal
float64[] l_y                 # mm/s, bearing L housing, vertical
float64[] r_x
float64[] r_y
