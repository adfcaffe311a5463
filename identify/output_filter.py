"""The observer's causal output stage: a Butterworth high-pass applied to each estimate, taking away
what the inputs cannot tell (a constant offset, slow drift). The modal sensor ships a first-order
0.02 Hz one (``identify.modal.DRIFT_CUTOFF``); the band a controller uses is the controller's own
(the SkyhookController passes external velocities through the first-order high-pass of its leaky
integrators, at ``1 / (2 pi integrator_time_constant)``, ``SKYHOOK_CUTOFF`` here), and the modal
fit sees both stages (``identify.modal.ModalBandDVS``'s ``loop_filter``).

The filter is designed by scipy (``signal.butter(order, cutoff, "highpass", fs=1/sample_time,
output="sos")``) and run as a cascade of second-order sections (transposed direct form II, as
``scipy.signal.sosfilt``), started at rest on the first estimate (the state ``sosfilt_zi(sos) *
zhat_0``; a high-pass then starts at 0). ``predict`` and the C engine (``obs_engine.c``) run the same
sections; the resource carries the sections and the unit initial state.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import signal

SKYHOOK_INTEGRATOR_TIME = 0.8
"""SkyhookController's integrator_time_constant [s] (its default): the band its own estimate has, and the
band it gives external velocities (``external_highpass``)."""
SKYHOOK_CUTOFF = 1.0 / (2.0 * np.pi * SKYHOOK_INTEGRATOR_TIME)
"""The corner [Hz] of the skyhook's leaky integrators (0.199 Hz)."""
TYPES = ("highpass",)
MAX_ORDER = 4


class OutputFilterError(ValueError):
    """A malformed output filter; the message names the field."""


@dataclass(frozen=True)
class OutputFilter:
    """A causal Butterworth high-pass of ``order`` (1 to 4) at ``cutoff`` [Hz] on every estimate."""

    cutoff: float = SKYHOOK_CUTOFF
    order: int = 1
    type: str = "highpass"

    def __post_init__(self) -> None:
        if self.type not in TYPES:
            raise OutputFilterError(f"output_filter.type = {self.type!r}: one of {', '.join(TYPES)}")
        if isinstance(self.order, bool) or not isinstance(self.order, int) or not 1 <= self.order <= MAX_ORDER:
            raise OutputFilterError(f"output_filter.order = {self.order!r}: an integer from 1 to {MAX_ORDER}")
        if isinstance(self.cutoff, bool) or not isinstance(self.cutoff, (int, float)) or not (
                np.isfinite(self.cutoff) and self.cutoff > 0):
            raise OutputFilterError(f"output_filter.cutoff = {self.cutoff!r}: a positive number of Hz")

    def sections(self, sample_time: float) -> np.ndarray:
        """(n, 6) second-order sections ``[b0, b1, b2, 1, a1, a2]`` at ``sample_time`` [s]."""
        if not self.cutoff < 0.5 / sample_time:
            raise OutputFilterError(f"output_filter.cutoff = {self.cutoff} Hz: must lie below the Nyquist "
                                    f"frequency {0.5 / sample_time:g} Hz")
        return signal.butter(self.order, self.cutoff, btype=self.type, fs=1.0 / sample_time, output="sos")

    def initial_state(self, sample_time: float) -> np.ndarray:
        """(n, 2) state of the sections at rest for a unit input (scaled by the first estimate)."""
        return signal.sosfilt_zi(self.sections(sample_time))

    def apply(self, z: np.ndarray, sample_time: float) -> np.ndarray:
        """Each column of ``z`` (n, k) filtered causally, at rest on its first sample."""
        z = np.asarray(z, float)
        if len(z) == 0:
            return z.copy()
        sos = self.sections(sample_time)
        zi = self.initial_state(sample_time)[:, :, None] * z[0][None, None, :] if z.ndim == 2 else (
            self.initial_state(sample_time) * z[0])
        return signal.sosfilt(sos, z, axis=0, zi=zi)[0]

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.type, "order": self.order, "cutoff": self.cutoff}

    @classmethod
    def from_dict(cls, d: Any, where: str = "output_filter") -> OutputFilter:
        if not isinstance(d, Mapping):
            raise OutputFilterError(f"{where}: must be an object")
        unknown = set(d) - {"type", "order", "cutoff"}
        if unknown:
            raise OutputFilterError(f"{where}: unknown field(s) {', '.join(sorted(unknown))}")
        for key in ("order", "cutoff"):
            if key not in d:
                raise OutputFilterError(f"{where}.{key}: missing")
        return cls(cutoff=d["cutoff"], order=d["order"], type=d.get("type", "highpass"))
