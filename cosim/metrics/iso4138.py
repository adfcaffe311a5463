"""ISO 4138 steady-state circular driving: steering-wheel angle gradient and understeer gradient."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar

import numpy as np
import pandas as pd

from ._signals import fit_line, lowpass_phaseless, signals


@dataclass(frozen=True)
class CircleResult:
    """Steady-state circle evaluation over an ay band.

    Attributes:
        steering_gradient: d(steering-wheel angle)/d(ay) [rad/(m/s^2)].
        understeer_gradient: K = steering_gradient / steering_ratio [rad/(m/s^2)]; on a constant
            radius the road-wheel angle is L/R + K ay, so K is the slope of the road-wheel angle.
        ay_range: the ay band used [m/s^2].
    """

    steering_gradient: float
    understeer_gradient: float
    ay_range: tuple[float, float]

    UNITS: ClassVar[Mapping[str, str]] = MappingProxyType(
        {"steering_gradient": "rad/(m/s2)", "understeer_gradient": "rad/(m/s2)", "ay_range": "m/s2"}
    )


def circle_result(log: pd.DataFrame, steering_ratio: float, ay_range: tuple[float, float] = (1.0, 4.0),
                  cutoff: float = 2.0) -> CircleResult:
    """Fit steering_wheel_angle [rad] against ay [m/s^2] (both low-passed at ``cutoff`` [Hz]) over
    ``ay_range`` (magnitudes, so left and right circles both work)."""
    sig = signals(log, ("steering_wheel_angle", "ay"))
    steer = lowpass_phaseless(sig["steering_wheel_angle"], sig.fs, cutoff)
    ay = lowpass_phaseless(sig["ay"], sig.fs, cutoff)
    side = np.sign(np.mean(ay))
    fit = fit_line(side * ay, side * steer, *ay_range)
    return CircleResult(fit.slope, fit.slope / steering_ratio, ay_range)
