"""ISO 7401 step steer: response times, peak response time, overshoot and the TB factor.

Time zero t50 is when the steering angle reaches 50 % of its step. For each response (yaw rate, and
ay when logged): response time = t50 to the first time at 90 % of the steady-state value; peak
response time = t50 to the peak; overshoot = (peak - steady) / steady. TB factor = yaw-rate peak
response time x |steady-state sideslip| [s rad] (x 57.3 for the s deg usually quoted). Steady-state
values are means over ``steady_window`` (default the last second of the log).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar

import numpy as np
import pandas as pd

from ._signals import crossing, signals


@dataclass(frozen=True)
class StepResponse:
    """One output's response to the steering step (units: the output's, and s for times).

    ``peak_response_time`` is nan and ``overshoot`` 0 when the response does not exceed its steady state.
    """

    steady: float
    gain: float
    response_time: float
    peak: float
    peak_response_time: float
    overshoot: float


@dataclass(frozen=True)
class StepSteerResult:
    """ISO 7401 step-steer evaluation; units in ``UNITS`` (gains per rad of steering-wheel angle)."""

    t50: float
    steering_step: float
    steering_rise_time: float
    yaw_rate: StepResponse
    ay: StepResponse | None
    sideslip_steady: float | None
    tb_factor: float | None

    UNITS: ClassVar[Mapping[str, str]] = MappingProxyType({
        "t50": "s", "steering_step": "rad", "steering_rise_time": "s", "yaw_rate.steady": "rad/s",
        "yaw_rate.gain": "1/s", "ay.steady": "m/s2", "ay.gain": "m/s2/rad", "response_time": "s",
        "peak_response_time": "s", "overshoot": "1", "sideslip_steady": "rad", "tb_factor": "s.rad",
    })


def _response(t: np.ndarray, x: np.ndarray, t10: float, t50: float, window: np.ndarray, step: float) -> StepResponse:
    """Response metrics of x to a steering step of ``step`` [rad] with time zero t50 [s]."""
    before = t < t10
    x0 = float(np.mean(x[before])) if before.any() else float(x[0])
    steady = float(np.mean(x[window]))
    norm = (x - x0) / (steady - x0)
    response_time = crossing(t, norm, 0.9, after=t50) - t50
    transient = (t >= t50) & (t < t[window][0])
    i = int(np.flatnonzero(transient)[np.argmax(norm[transient])]) if transient.any() else int(np.argmax(norm))
    exceeds = norm[i] > 1.0
    peak = float(x[i]) if exceeds else steady
    return StepResponse(
        steady=steady,
        gain=(steady - x0) / step,
        response_time=float(response_time),
        peak=peak,
        peak_response_time=float(t[i] - t50) if exceeds else float("nan"),
        overshoot=float((peak - steady) / (steady - x0)) if exceeds else 0.0,
    )


def step_steer_result(log: pd.DataFrame, steady_window: tuple[float, float] | None = None) -> StepSteerResult:
    """Evaluate a step-steer log: time [s], steering_wheel_angle [rad], yaw_rate [rad/s]; ay [m/s^2]
    and sideslip [rad] when present. ``steady_window`` = (start, end) [s] of the steady state."""
    optional = [c for c in ("ay", "sideslip") if c in log.columns]
    sig = signals(log, ("steering_wheel_angle", "yaw_rate", *optional))
    t, steer = sig.time, sig["steering_wheel_angle"]
    start, end = steady_window if steady_window is not None else (t[-1] - 1.0, t[-1])
    window = (t >= start) & (t <= end)
    if not window.any():
        raise ValueError(f"steady_window: no samples in [{start}, {end}] s")
    step = float(np.mean(steer[window]) - steer[0])
    if step == 0.0:
        raise ValueError("step steer: the steering angle does not change")
    u = (steer - steer[0]) / step
    t10, t50, t90 = (crossing(t, u, level) for level in (0.1, 0.5, 0.9))
    yaw = _response(t, sig["yaw_rate"], t10, t50, window, step)
    ay = _response(t, sig["ay"], t10, t50, window, step) if "ay" in sig.values else None
    beta = float(np.mean(sig["sideslip"][window])) if "sideslip" in sig.values else None
    tb = yaw.peak_response_time * abs(beta) if beta is not None else None
    return StepSteerResult(t50=t50, steering_step=step, steering_rise_time=t90 - t10, yaw_rate=yaw, ay=ay,
                           sideslip_steady=beta, tb_factor=tb)
