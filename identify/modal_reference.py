"""Reference modal velocities computed off-line from the body accelerometers, as the seed's test
vehicle did during development: the three body accelerometers (above the front-left, front-right
and rear-left wheels) give heave, pitch and roll acceleration of the sprung mass by the mounting
geometry, integrated and high-passed with a zero-phase filter (a non-causal computation, allowed
off-line). These are the targets z of the modal virtual sensor; the plant's truth only scores."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
from scipy import integrate, signal

REFERENCE_HIGHPASS = 0.1
"""Corner frequency [Hz] of the zero-phase high-pass that removes the integration drift."""
COLUMNS = ("heave_velocity_reference", "roll_rate_reference", "pitch_rate_reference")


def accelerometer_geometry(p: Mapping[str, float]) -> np.ndarray:
    """The 3x3 map from [heave, roll, pitch] acceleration of the sprung mass to the three body
    accelerometers fl, fr, rl (body corner: heave - x_i pitch + y_i roll, x from the sprung CoG)."""
    L, a = p["wheelbase"], p["cog_to_front_axle"]
    ms = p["mass"] - 2.0 * p["unsprung_mass_front"] - 2.0 * p["unsprung_mass_rear"]
    a_s = (p["mass"] * a - 2.0 * p["unsprung_mass_rear"] * L) / ms
    xf, xr = a_s, -(L - a_s)
    tf, tr = p["track_front"], p["track_rear"]
    return np.array([[1.0, 0.5 * tf, -xf], [1.0, -0.5 * tf, -xf], [1.0, 0.5 * tr, -xr]])


def modal_reference(accels: np.ndarray, sample_time: float, parameters: Mapping[str, float],
                    highpass: float = REFERENCE_HIGHPASS) -> np.ndarray:
    """Heave velocity, roll rate, pitch rate (n x 3) from the body accelerations (n x 3: fl, fr, rl)."""
    modal_acc = np.linalg.solve(accelerometer_geometry(parameters), np.asarray(accels, float).T).T
    vel = integrate.cumulative_trapezoid(modal_acc, dx=sample_time, axis=0, initial=0.0)
    sos = signal.butter(2, highpass, btype="highpass", fs=1.0 / sample_time, output="sos")
    return signal.sosfiltfilt(sos, vel, axis=0)


def add_modal_reference(data: pd.DataFrame, units: dict[str, str],
                        parameters: Mapping[str, float]) -> tuple[pd.DataFrame, dict[str, str]]:
    """``data`` with the three reference columns added (when it has the body accelerometers)."""
    cols = ["body_accel_fl", "body_accel_fr", "body_accel_rl"]
    if not all(c in data.columns for c in cols) or len(data) < 16:
        return data, units
    h = float(np.median(np.diff(data["time"].to_numpy(float))))
    ref = modal_reference(data[cols].to_numpy(float), h, parameters)
    out = data.copy()
    for k, name in enumerate(COLUMNS):
        out[name] = ref[:, k]
    return out, {**units, COLUMNS[0]: "m/s", COLUMNS[1]: "rad/s", COLUMNS[2]: "rad/s"}
