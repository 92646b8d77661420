# Run-up through the first critical (~2100 rpm on the paper's bearings: tpjb-rig modes --speed 2500 -> 35 Hz).
name: run_up
description: 1200 -> 3200 rpm at 1000 rpm/s with the paper's unbalance; 1X peaks near the first critical
duration_s: 2.4
sample_rate: 2000
block_size: 200          # 0.1 s blocks: the time resolution of events
rebase_rpm: 500          # fresh modal basis and THD viscosity every 500 rpm
initial: {speed_rpm: 1200, unbalance: 0.0346}
events:
  - t: 0.2
    speed: {profile: run_up, rpm: 3200, rate_rpm_per_s: 1000}
