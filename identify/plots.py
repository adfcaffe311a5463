"""Figures like the seed's 3 to 5: the measured signal against the estimates over one experiment."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from vsensor.cosim.units import RAD_TO_DEG  # noqa: E402

from .dataset import Experiment  # noqa: E402
from .regressors import signal_matrix  # noqa: E402
from .scores import highpass  # noqa: E402
from .signals import SensorKind  # noqa: E402

_QUANTITY = {"yaw_rate_virtual": "Yaw rate", "heave_velocity_virtual": "Heave velocity",
             "roll_rate_virtual": "Roll rate", "pitch_rate_virtual": "Pitch rate"}


def estimate_plot(exp: Experiment, kind: SensorKind, estimates: Mapping[str, np.ndarray], path: Path,
                  modal: bool = False) -> Path:
    """One panel per output: the development sensor (measured), the plant's truth and each estimate;
    a lower panel per output with the estimation errors against the truth."""
    t = exp.column("time")
    sensor = signal_matrix(exp, [p.column for p in kind.z])
    truth = signal_matrix(exp, list(kind.truth))
    nz = len(kind.z)
    fig, axes = plt.subplots(2, nz, figsize=(6.5 * nz, 6.5), sharex=True, squeeze=False)
    for k, port in enumerate(kind.z):
        deg = port.unit == "rad/s"
        f, unit = (RAD_TO_DEG, "deg/s") if deg else (1.0, port.unit)

        def prep(x: np.ndarray) -> np.ndarray:
            return f * (highpass(x, exp.sample_time) if modal else x)

        ax, ax_e = axes[0, k], axes[1, k]
        ax.plot(t, prep(sensor[:, k]), color="0.6", lw=2.0, label="measured (development sensor)")
        ax.plot(t, prep(truth[:, k]), color="k", lw=0.8, ls="--", label="true (plant)")
        for name, z in estimates.items():
            zk = np.asarray(z, float).reshape(len(t), -1)[:, k]
            ax.plot(t, prep(zk), lw=1.0, label=name)
            ax_e.plot(t, prep(zk) - prep(truth[:, k]), lw=0.8, label=name)
        q = _QUANTITY.get(port.name, port.name)
        hp = " (high-passed 0.2 Hz)" if modal else ""
        ax.set_ylabel(f"{q} [{unit}]")
        ax.set_title(f"{q}{hp}")
        ax_e.set_ylabel(f"{q} error [{unit}]")
        ax_e.set_xlabel("Time [s]")
        ax.grid(alpha=0.3)
        ax_e.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, loc="best")
    fig.suptitle(f"{kind.name} virtual sensor, {exp.split} experiment {exp.name}\n"
                 f"{exp.scenario.get('description', '')}", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
