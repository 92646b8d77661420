# Clearance loss on bearing L at operating speed (journal thermal growth / wipe: C_b and C_p lose 70 % of C_b).
# NOT YET A RUB: in this model the film stays ~19 um thick at 10 000 rpm after a 0.7 C_b loss, and a larger loss
# (>= 0.8) or an added heavy side load drives the THD solution to runaway; contact only appears as a spike at the
# instant of an abrupt loss (an artefact of the step). tests/test_scenario.py keeps the rub signature as a strict
# xfail until a gradual clearance-loss mechanism (severity ramp) reaches contact. See the closing notes.
name: clearance_loss_rub
description: 10000 rpm; clearance loss 0.7 C_b on bearing L at 0.2 s
duration_s: 0.8
sample_rate: 10000
block_size: 1000
initial: {speed_rpm: 10000, unbalance: 0.0346}
events:
  - t: 0.2
    inject: {fault: clearance_loss, bearing: L, severity: 0.7}
