# Oil supply temperature rise on both bearings (cooler failure): hotter pads, lower viscosity, lower K.
name: oil_temperature
description: 10000 rpm; supply temperature +10 K on L and R at 0.2 s
duration_s: 0.6
sample_rate: 10000
block_size: 1000
initial: {speed_rpm: 10000, unbalance: 0.0346}
events:
  - t: 0.2
    inject: {fault: supply_temperature, bearing: L, severity: 10}
  - t: 0.2
    inject: {fault: supply_temperature, bearing: R, severity: 10}
