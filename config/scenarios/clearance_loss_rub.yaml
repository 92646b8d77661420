# Clearance loss on bearing L at operating speed (journal thermal growth: C_b and C_p lose 70 % of C_b),
# with a misalignment side load pressing the journal onto the loaded pads.
name: clearance_loss_rub
description: 10000 rpm; clearance loss 0.7 C_b on L at 0.2 s, then a 40 kN downward side load on L at 0.4 s
duration_s: 0.8
sample_rate: 10000
block_size: 1000
initial: {speed_rpm: 10000, unbalance: 0.0346}
events:
  - t: 0.2
    inject: {fault: clearance_loss, bearing: L, severity: 0.7}
  - t: 0.4
    inject: {fault: side_load, bearing: L, severity: 40000, angle_deg: 270}
