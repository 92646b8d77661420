"""Unit conversions used inside the model (SI inside; rpm only in names ending `_rpm`)."""
import math

TWO_PI = 2.0 * math.pi
RPM = TWO_PI / 60.0  # rad/s per rpm
