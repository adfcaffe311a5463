"""Plots of a closed-loop vehicle run (PNG, matplotlib without a display)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

DEG = 180.0 / np.pi


def _panel(ax, t: np.ndarray, df: pd.DataFrame, columns: list[tuple[str, str]], scale: float,
           ylabel: str) -> None:
    for col, label in columns:
        if col in df.columns:
            ax.plot(t, df[col].to_numpy(dtype=float) * scale, label=label, lw=1.0)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if ax.lines:
        ax.legend(loc="best", fontsize=7)


Panel = tuple[list[tuple[str, str]], float, str]   # (column, label) pairs, scale, y label


def _figure(df: pd.DataFrame, panels: list[Panel], path: Path, title: str) -> Path:
    """One panel per row, sharing the time axis; columns missing from df are skipped."""
    t = df["time"].to_numpy()
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 2.5 * len(panels)), sharex=True)
    for ax, (columns, scale, ylabel) in zip(axes, panels):
        _panel(ax, t, df, columns, scale, ylabel)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def handling_plot(df: pd.DataFrame, path: Path, title: str) -> Path:
    """Steering, yaw rates (truth, sensor, ESP's reference and used), ay and sideslip, brake torques."""
    return _figure(df, [
        ([("driver.steering_wheel_angle", "steering-wheel angle")], DEG, "deg"),
        ([("plant.yaw_rate", "yaw rate (truth)"), ("plant.yaw_rate_sensor", "sensor"),
          ("esp.yaw_rate_reference", "ESP reference"), ("esp.yaw_rate_used", "ESP used")], DEG, "deg/s"),
        ([("plant.ay", "ay (truth) [m/s2]"), ("plant.sideslip", "sideslip [rad]")], 1.0, "m/s2, rad"),
        ([(f"esp.brake_torque_{c}", c) for c in ("fl", "fr", "rl", "rr")], 1.0, "N.m"),
    ], path, title)


def ride_plot(df: pd.DataFrame, path: Path, title: str) -> Path:
    """Body accelerations, modal velocities (truth and used by the skyhook), damper currents."""
    return _figure(df, [
        ([(f"plant.body_accel_{c}", c) for c in ("fl", "fr", "rl")], 1.0, "m/s2"),
        ([("plant.heave_velocity", "heave velocity"), ("skyhook.heave_velocity_used", "used by skyhook")],
         1.0, "m/s"),
        ([("plant.roll_rate", "roll rate"), ("plant.pitch_rate", "pitch rate"),
          ("skyhook.roll_rate_used", "roll used"), ("skyhook.pitch_rate_used", "pitch used")], DEG, "deg/s"),
        ([(f"skyhook.damper_current_{c}", c) for c in ("fl", "fr", "rl", "rr")], 1.0, "A"),
    ], path, title)
