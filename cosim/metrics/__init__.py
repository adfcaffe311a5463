"""Metrics on logs (pandas DataFrames with a ``time`` column [s] and INTERFACES.md column names).

- :mod:`.fmvss126`: characteristic amplitude A, sine-with-dwell yaw-rate ratios, displacement, spin.
- :mod:`.iso7401`: step-steer response times, overshoot, TB factor.
- :mod:`.iso3888`: ISO 3888-2 course geometry and the cone-hit check.
- :mod:`.iso4138`: steady-state circle steering and understeer gradients.
- :mod:`.iso2631`: the Wk weighting and a_w.
- :mod:`.ride`: RMS roll/pitch rates, dynamic tyre load, a_w of the body accelerometers.
"""

from .fmvss126 import (
    CharacteristicAmplitude,
    SineWithDwellResult,
    SpinLimits,
    angle_at_03g,
    characteristic_amplitude,
    series_passed,
    sine_with_dwell_result,
)
from .iso2631 import weighted, weighted_rms, wk_analog, wk_magnitude, wk_sos
from .iso3888 import ConeCheck, Footprint, Gate, LaneChangeCourse, cone_check, iso3888_2_course
from .iso4138 import CircleResult, circle_result
from .iso7401 import StepResponse, StepSteerResult, step_steer_result
from .ride import RideSummary, TyreLoad, comfort, dynamic_tyre_load, ride_summary, rms_rates

__all__ = [
    "CharacteristicAmplitude", "CircleResult", "ConeCheck", "Footprint", "Gate", "LaneChangeCourse",
    "RideSummary", "SineWithDwellResult", "SpinLimits", "StepResponse", "StepSteerResult", "TyreLoad",
    "angle_at_03g", "characteristic_amplitude", "circle_result", "comfort", "cone_check",
    "dynamic_tyre_load", "iso3888_2_course", "ride_summary", "rms_rates", "series_passed",
    "sine_with_dwell_result", "step_steer_result", "weighted", "weighted_rms", "wk_analog",
    "wk_magnitude", "wk_sos",
]
