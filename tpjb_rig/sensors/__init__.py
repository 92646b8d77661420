"""Measured signals: proximity probes, keyphasor and housing velocity between the model and the topics (issue 9).

`SensorChain.from_config(cfg, seed, sample_rate).measure(block) -> MeasuredBlock`; pure numpy/scipy, no ROS.
"""
from .chain import PROBE_NAMES, VELOCITY_NAMES, MeasuredBlock, SensorChain

__all__ = ["MeasuredBlock", "SensorChain", "PROBE_NAMES", "VELOCITY_NAMES"]
