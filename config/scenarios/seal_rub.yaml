# Disk-seal rub: a seal ring of 50 um radial clearance whose centre sits 1.2 clearances below the disk's static
# position (touching at rest): partial rub every revolution at 10 000 rpm.
name: seal_rub
description: 10000 rpm; seal ring (c = 50 um, k = 5e7 N/m, f = 0.2) offset 1.2 c downwards injected at 0.2 s
duration_s: 0.6
sample_rate: 10000
block_size: 1000
initial: {speed_rpm: 10000, unbalance: 0.0346}
events:
  - t: 0.2
    inject: {fault: seal_rub, severity: 1.2, clearance: 50.0e-6, stiffness: 5.0e7, friction: 0.2, angle_deg: 270}
