# Coast-down through the first critical (linear deceleration).
name: coast_down
description: 3200 -> 1200 rpm at 1000 rpm/s with the paper's unbalance
duration_s: 2.4
sample_rate: 2000
block_size: 200
rebase_rpm: 500
initial: {speed_rpm: 3200, unbalance: 0.0346}
events:
  - t: 0.2
    speed: {profile: coast_down, rpm: 1200, rate_rpm_per_s: 1000}
