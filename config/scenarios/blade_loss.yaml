# Blade loss at 10 000 rpm: a step of unbalance (0.05 kg m at 90 deg from the keyphasor, vector-added).
name: blade_loss
description: steady 10000 rpm, then 0.05 kg m lost at 90 deg at t = 0.5 s; 1X amplitude and phase step
duration_s: 1.0
sample_rate: 10000
block_size: 1000
initial: {speed_rpm: 10000, unbalance: 0.0346}
events:
  - t: 0.5
    unbalance: {add: 0.05, phase_deg: 90}
