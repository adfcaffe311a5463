"""Unit constants, in one place: multiply a value in the named unit by the
constant to get SI (``13.5 * DEG`` is 13.5 degrees in radians), divide to go
back (``angle / DEG`` in degrees). RAD_TO_DEG and MS_TO_KMH are the inverses, for
scaling plots."""

from __future__ import annotations

import math

#: one degree, in radians
DEG = math.pi / 180.0
#: radians to degrees (the plot scale factor): angle * RAD_TO_DEG is in degrees
RAD_TO_DEG = 180.0 / math.pi
#: one km/h, in m/s
KMH = 1.0 / 3.6
#: m/s to km/h (speed * MS_TO_KMH is in km/h)
MS_TO_KMH = 3.6
#: standard gravity, m/s2 (ISO 80000-3)
G = 9.80665
