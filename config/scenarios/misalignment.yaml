# Misalignment as a static side load on journal L (5 kN horizontal): the L journal moves by ~F/K.
name: misalignment
description: 10000 rpm; 5 kN side load along +X on journal L at 0.2 s
duration_s: 0.6
sample_rate: 10000
block_size: 1000
initial: {speed_rpm: 10000, unbalance: 0.0346}
events:
  - t: 0.2
    inject: {fault: side_load, bearing: L, severity: 5000, angle_deg: 0}
