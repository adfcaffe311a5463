"""The modal virtual sensor from the suspension forces: body modal velocities are integrals of the
spring and damper forces over the sprung mass and inertias, so the regressor holds, per corner, a
bank of causal leaky integrals (time constants ``taus``) of the stroke and of the damper map's terms
(digressive shape of the stroke rate, its magnitude, both times the valve current, and the valve
current itself), plus the stroke and its rate. A linear map of the bank is a sum of first-order
filters of the forces (an output-error model with fixed poles), which covers every corner
combination (heave = sum, roll = left - right, pitch = front - rear) and the damper map's current
dependence, so the fit stays a ridge regression.

The stroke enters less its static level (a slow high-pass, ``STROKE_LEVEL_TIME``), and that
high-pass and the stroke rate start in the steady state of the first sample: no estimate depends on
a stroke's level, so a stroke sensor's zero or a payload's static stroke gives no start-up transient
(with filters started at rest, strokes 10 mm off took the heave fit on a class B road from 59 to
37 %, 20 mm to -3 %).

What makes it generalise (``ModalBandDVS.fit``):

- the observer delivers the modal velocities themselves, not a controller's band of them: its own
  causal output stage (``output_filter``, :mod:`.output_filter`) is a first-order high-pass at
  ``DRIFT_CUTOFF`` (0.02 Hz) that only takes away a constant offset and drift, which no stroke or
  current tells. The band a controller uses is the controller's business: the SkyhookController
  passes external velocities through the same leaky integrators as its accelerometer estimate
  (``external_highpass``, a first-order high-pass at 0.2 Hz, ``loop_filter`` here), so the control
  law sees either source in one band;
- the fit (``fit_band``, one for every output or one per output) is made by default on both
  criteria at once ("joint"): the rows as ``vsensor evaluate`` scores (columns and targets high-passed
  at ``MODAL_HIGHPASS``, zero-phase) and the rows the skyhook's law sees (columns and targets through
  the output filter and the controller's band, causal), the second block scaled, per experiment and
  output, to the first block's energy and weighted by ``loop_weight``; the skyhook's own low-pass on
  the velocities (8 Hz) is left out of that band, and ``loop_filter`` is the skyhook's high-pass at
  its default ``integrator_time_constant`` (pass another for another calibration). The scored band alone leaves the 0.05
  to 0.2 Hz band free, which the controller's first-order high-pass still passes (by half at
  0.1 Hz): with ``loop_weight`` 0 the fit in the controller's band is -120 / -44 / -43 % on the
  validation experiments (heave / roll / pitch; these figures are of the 0.2 to 5 s bank,
  ``SLOW_TAUS``). ``LOOP_WEIGHT`` 1 is the smallest of 3, 1, 0.3,
  0.1, 0.03 and 0.01 that keeps the fit in the controller's band on the validation experiments where
  the controller's band alone puts it (72.9 / 41.1 / 64.7 against 73.2 / 40.4 / 64.5 %), while the
  scored fit there rises from 76.3 % ("output") to 78.3 % (heave) and from 62.8 to 64.3 % (pitch); 0.3 costs 2.2
  points of heave in the controller's band. "output" fits the controller's band alone, "scored"
  the scored band alone, "target" the columns as "output" and the targets as scored;
- before the skyhook high-passed external velocities itself, the observer shipped the controller's
  band as its output stage (a first-order high-pass at 0.2 Hz) and scored 66.7 / 42.2 / 64.5 % on the
  held-out tests: a causal high-pass's phase lead at 0.2 to 1 Hz is an error of the zero-phase
  score, so much that the skyhook's own accelerometer estimate, the truth through that filter,
  scores 79.8 / 89.9 / 89.9 % there (``benchmarks/modal_ceiling.py``'s reference row). The old fit
  without its 0.2 Hz stage scores 77.7 / 44.6 / 67.5 % and, now that the skyhook applies that
  high-pass itself, gives it the same velocities;
- what is left to the fit as scored is small: fed the plant's true suspension forces (ideal strokes
  and the true damper forces, the same bank of integrals), a least-squares fit on the campaign's
  modal experiments reaches 88.8 / 65.2 / 82.2 % on the held-out ones (``benchmarks/modal_ceiling.py``;
  on the campaign before the skyhook's impact gains 89.1 / 65.0 / 83.6, with the bank of 0.2 to 5 s
  89.0 / 60.9 / 84.8 %).
  Roll and pitch are also moved by the tyre forces through the suspension's geometry (roll-centre
  and anti-dive / anti-squat jacking: 89.2 / 86.9 / 88.9 % with them), heave by the payload
  (95.6 % with each experiment's mass known); neither is seen by a stroke or a current, and the
  plant's strokes read from the loaded ride height, so they do not show the payload either;
- each experiment (and output) is weighted by the inverse of its reference's energy, so the short
  bumps count as much as the long roads (the fit maximises the mean fit, not the pooled one); an
  output that hardly moves in an experiment (roll over a symmetric bump) is left out of its weight;
- the car is left-right symmetric: heave and pitch weigh the left and right corner of an axle alike,
  roll with opposite signs (``symmetric``: half the coefficients, and no heave or pitch read from a
  one-sided roll of the features);
- the ridge parameter is chosen on the validation experiments by the same mean fit (for "joint", on
  both blocks of rows).

The spec it writes is a plain ``linear`` structure: ``predict`` and the observer FMU run it with
the ``filter``, ``digressive``, ``abs`` and ``product`` feature ops, then the spec's ``output_filter``
(``output_filter_`` of the fitted estimator).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import signal

from .dataset import Dataset, Experiment
from .features import Feature, FeatureSet, damper_terms, raw_features
from .frontend import Frontend
from .linear import LinearDVS, fit_split
from .output_filter import OutputFilter
from .regressors import target
from .scores import MODAL_HIGHPASS
from .signals import SensorKind

TAUS: tuple[float, ...] = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0)
"""Time constants [s] of the leaky integrals: the bank covers the band from 0.03 Hz up. The two
shortest follow the transient of a bump or a pothole (the wheel's fast stroke through the
digressive part of the damper curve): on the default campaign the validation score is 0.320
against 0.325 without them (``SLOW_TAUS``), the held-out fits 77.1 / 53.0 / 71.3 % (heave / roll /
pitch); on the campaign collected before the skyhook's impact gains (whose currents over the
potholes differ) 79.9 / 53.1 / 73.7 against 79.3 / 48.4 / 69.7 %, and 0.02 s as well scored
0.323, 0.1 s alone 0.325."""
SLOW_TAUS: tuple[float, ...] = TAUS[2:]
"""The bank without its two shortest time constants (the shipped bank before them)."""
DERIVATIVE_TIME = 0.005
"""Time constant [s] of the low-pass on the stroke rates."""
STROKE_LEVEL_TIME = 10.0
"""Time constant [s] of the high-pass that takes each stroke's static level away before the force
terms are formed (a stroke sensor's zero, the static stroke of a payload are not body motion)."""
VALVE_TIME = 0.015
"""Time constant [s] of the damper valve's current lag (VehiclePlant's default)."""
ALPHAS: tuple[float, ...] = (1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3)
SETTLE = 0.5
"""Seconds at the start of each experiment left out of the fit (the filters start at rest)."""
QUIET = 0.05
"""An output is left out of an experiment's weight when its RMS is below this fraction of the median
RMS of that output over the training experiments (roll over a symmetric bump)."""
FIT_BANDS = ("output", "scored", "target", "joint")
"""Where the fit is made: in the band the controller sees, through the observer's output filter and
the consumer's band (``loop_filter``) ("output"); in the band ``vsensor evaluate`` scores
(zero-phase high-pass at ``MODAL_HIGHPASS``, "scored"); the columns as "output" and the targets as
scored ("target"); or both criteria together, the controller's band weighted by ``loop_weight``
("joint")."""
FIT_BAND = "joint"
"""The default fit band (one for every output, or one per output)."""
LOOP_WEIGHT = 1.0
"""Weight of the controller's band against the scored band in the "joint" fit (per experiment, both
blocks scaled to the same reference energy first)."""
DRIFT_CUTOFF = 0.02
"""Corner [Hz] of the observer's own output stage: a first-order high-pass that takes away what no
stroke or current tells, a constant offset and drift below 0.02 Hz (time constant 8 s); its phase
lead at the body's modes, 1 to 2 Hz, is below 1.2 degrees."""
CORNERS = ("fl", "fr", "rl", "rr")
Blocks = tuple[tuple[np.ndarray, np.ndarray], ...]
"""Blocks of rows of one experiment, each (regressor columns, targets)."""
Part = tuple[np.ndarray, Blocks]
"""One experiment as the fit sees it: its raw regressor and its blocks of rows."""
ODD = (False, True, False)
"""Per output (heave, roll, pitch): whether it is odd under the left-right mirror."""


def band_features(kind: SensorKind, taus: Sequence[float] = TAUS, sample_time: float = 0.005,
                  derivative_time: float = DERIVATIVE_TIME, valve_time: float = VALVE_TIME,
                  stroke_level_time: float = STROKE_LEVEL_TIME) -> FeatureSet:
    """The strokes less their static level and the stroke rates (group ``y``) and the leaky integrals
    of the force terms (group ``u``) per corner; the intermediates are group ``s`` (not in the
    regressor). The stroke's high-pass and its rate start in the steady state of the first sample, so
    no feature depends on the level of a stroke: an offset of a stroke sensor changes no estimate."""
    ports = raw_features(kind).ports
    h = sample_time
    a_v = float(np.exp(-h / valve_time))
    a_s = float(np.exp(-h / stroke_level_time))
    feats: list[Feature] = []
    for c in CORNERS:
        s, i = f"stroke_{c}", f"damper_current_{c}"
        if not {s, i} <= set(ports):
            continue
        moving = f"stroke_motion_{c}"
        feats += [
            Feature(s, "input", (s,), group="s", unit="m", description=f"damper stroke {c}"),
            Feature(moving, "filter", (s,), (a_s, 1.0, -1.0, 1.0), group="y", unit="m",
                    description=f"{s} less its static level (first-order high-pass, {stroke_level_time:g} s, "
                                "from the steady state of the first sample)"),
            Feature(f"current_{c}", "input", (i,), group="s", unit="A", description=f"damper current command {c}"),
            Feature(f"valve_current_{c}", "filter", (f"current_{c}",), (a_v, 0.0, 1.0 - a_v), group="s", unit="A",
                    description=f"{i} through the valve's first-order lag ({valve_time:g} s)"),
            *damper_terms(c, f"valve_current_{c}", derivative_time, h, rate_group="y", steady_start=True),
        ]
        for src in (moving, f"damper_shape_{c}", f"damper_shape_abs_{c}", f"damper_shape_current_{c}",
                    f"damper_shape_abs_current_{c}", f"valve_current_{c}"):
            for tau in taus:
                a = float(np.exp(-h / tau))
                feats.append(Feature(f"integral_{tau:g}s_{src}", "filter", (src,), (a, h, 0.0), group="u",
                                     description=f"leaky integral of {src} ({tau:g} s)"))
    return FeatureSet(ports, tuple(feats))


def _band(x: np.ndarray, sample_time: float) -> np.ndarray:
    """Every column high-passed as ``vsensor evaluate`` scores (:func:`.scores.highpass`)."""
    sos = signal.butter(2, MODAL_HIGHPASS, btype="highpass", fs=1.0 / sample_time, output="sos")
    return signal.sosfiltfilt(sos, x, axis=0)


class ModalBandDVS(LinearDVS):
    """Linear DVS on :func:`band_features`, fitted as scored and in the skyhook's band with every experiment
    weighted alike (see the module docstring); writes a ``linear`` structure and the output filter
    (``output_filter_``, ``None`` for none) that the spec applies to its estimates."""

    def __init__(self, taus: Sequence[float] = TAUS, alphas: Sequence[float] = ALPHAS, lags: int = 0,
                 derivative_time: float = DERIVATIVE_TIME, symmetric: bool = True,
                 output_filter: OutputFilter | None = OutputFilter(cutoff=DRIFT_CUTOFF),
                 fit_band: str | Sequence[str] = FIT_BAND, stroke_level_time: float = STROKE_LEVEL_TIME,
                 loop_filter: OutputFilter | None = OutputFilter(), loop_weight: float = LOOP_WEIGHT) -> None:
        super().__init__(nu=lags, ny=lags, features="modal-band", alphas=alphas)
        bands = (fit_band,) if isinstance(fit_band, str) else tuple(fit_band)
        bad = [b for b in bands if b not in FIT_BANDS]
        if bad or not bands:
            raise ValueError(f"ModalBandDVS: fit_band = {fit_band!r}: each one of {', '.join(FIT_BANDS)}")
        self.fit_band = fit_band
        self.taus = tuple(taus)
        self.lags = lags
        self.derivative_time = derivative_time
        self.stroke_level_time = stroke_level_time
        self.symmetric = symmetric
        self.output_filter = output_filter
        self.loop_filter = loop_filter
        if not (np.isfinite(loop_weight) and loop_weight >= 0):
            raise ValueError(f"ModalBandDVS: loop_weight = {loop_weight!r}: a number >= 0")
        self.loop_weight = float(loop_weight)

    def _bands(self, nz: int) -> tuple[str, ...]:
        """The fit band of each of the ``nz`` outputs."""
        bands = (self.fit_band,) if isinstance(self.fit_band, str) else tuple(self.fit_band)
        if len(bands) == 1:
            return bands * nz
        if len(bands) != nz:
            raise ValueError(f"ModalBandDVS: fit_band has {len(bands)} entries for {nz} outputs")
        return bands

    def _loop(self, x: np.ndarray, sample_time: float) -> np.ndarray:
        """``x`` as the controller sees it: through the output filter, then the consumer's band."""
        for f in (self.output_filter, self.loop_filter):
            if f is not None:
                x = f.apply(x, sample_time)
        return x

    def _in_loop(self) -> bool:
        return self.output_filter is not None or self.loop_filter is not None

    def _columns(self, x: np.ndarray, sample_time: float, band: str) -> np.ndarray:
        """The regressor columns as the fit sees them: in the controller's band (causal, as the
        estimate reaches it) unless ``band`` is "scored" or there are no filters."""
        if self._in_loop() and band in ("output", "target"):
            return self._loop(x, sample_time)
        return _band(x, sample_time)

    def _targets(self, z: np.ndarray, sample_time: float, band: str) -> np.ndarray:
        """The targets as the fit sees them: in the controller's band (``band`` "output"), or as
        ``vsensor evaluate`` scores them."""
        if self._in_loop() and band == "output":
            return self._loop(z, sample_time)
        return _band(z, sample_time)

    def _parts(self, front: Frontend, data: Dataset, kind: SensorKind, band: str) -> list[Part]:
        """Per experiment (after the settling time): the raw regressor and the blocks of rows the fit
        sees, each (columns, targets): one block, or for "joint" the rows as scored and the rows in
        the controller's band."""
        out = []
        for e in data:
            k = int(round(SETTLE / e.sample_time))
            w, z, h = front.raw(e), target(e, kind), e.sample_time
            if band == "joint" and self._in_loop():
                blocks = ((_band(w, h)[k:], _band(z, h)[k:]), (self._loop(w, h)[k:], self._loop(z, h)[k:]))
            else:
                blocks = ((self._columns(w, h, band)[k:], self._targets(z, h, band)[k:]),)
            out.append((w[k:], blocks))
        return out

    def _gains(self, blocks: Blocks, j: int, e0: float) -> tuple[float, ...]:
        """Weight of each block of rows for output ``j`` relative to the first: the controller's band
        scaled to ``e0``, the first block's energy of that output, times ``loop_weight``."""
        if len(blocks) == 1:
            return (1.0,)
        e1 = float(np.mean(blocks[1][1][:, j] ** 2))
        return 1.0, self.loop_weight * e0 / e1 if e1 > 0 else 0.0

    def fit(self, dataset: Dataset, kind: SensorKind) -> ModalBandDVS:
        train, val = fit_split(dataset)
        feats = band_features(kind, self.taus, train.sample_time, self.derivative_time,
                              stroke_level_time=self.stroke_level_time)
        front = Frontend.for_kind(kind, feats, self.lags, self.lags)
        nz = len(kind.z)
        bands = self._bands(nz)
        parts = {b: (self._parts(front, train, kind, b), self._parts(front, val, kind, b) if val else [])
                 for b in dict.fromkeys(bands)}
        # one normalisation for the frontend (the spec has one per regressor column): the scale of the
        # first output's first block; an output fitted in another band sees its columns scaled a little
        # differently, which reweights only its ridge penalty (its own alpha is picked on validation)
        tr0 = parts[bands[0]][0]
        raw = np.vstack([w for w, _ in tr0])
        mean = raw.mean(axis=0)
        scale = np.vstack([blocks[0][0] for _, blocks in tr0]).std(axis=0)
        ties = [mirror_map(front.width, ODD[j] if j < len(ODD) else False) if self.symmetric else np.eye(front.width)
                for j in range(nz)]
        if self.symmetric:     # mirrored columns share a scale: tied standardised coefficients stay tied
            scale = np.abs(ties[0]) @ (np.abs(ties[0]).T @ scale) / 2.0
        self.frontend_ = front = front.with_normalisation(mean, scale)
        sc = front.scale
        p = front.width
        grams = {b: [[(wb / sc).T @ (wb / sc) for wb, _ in blocks] for _, blocks in tr]
                 for b, (tr, _) in parts.items()}
        coef = np.zeros((nz, p))
        alpha = np.zeros(nz)
        self.validation_fit_ = np.full(nz, np.nan)
        self.validation_fit_loop_ = np.full(nz, np.nan)
        for j in range(nz):
            tr, va = parts[bands[j]]
            # the experiment's weight and the quiet floor from its first block (as scored for "joint")
            energy = np.array([np.mean(blocks[0][1][:, j] ** 2) for _, blocks in tr])
            rms = np.sqrt(energy)
            floor = QUIET * np.median(rms)
            A = np.zeros((p, p))
            b = np.zeros(p)
            for (_, blocks), r, e0, gs in zip(tr, rms, energy, grams[bands[j]]):
                if r < floor:
                    continue
                wgt = 1.0 / (r * r * len(blocks[0][1]))
                for (wb, zb), g, gain in zip(blocks, gs, self._gains(blocks, j, float(e0))):
                    A += wgt * gain * g
                    b += wgt * gain * ((wb / sc).T @ zb[:, j])
            tie = ties[j]
            A, b = tie.T @ A @ tie, tie.T @ b
            norm = len(b) / np.trace(A)
            A, b = A * norm, b * norm
            best = (-np.inf, None, self.alphas[0], (np.nan, np.nan))
            for a in self.alphas:
                theta = tie @ np.linalg.solve(A + a * np.eye(len(b)), b)
                fits = [_mean_fit(theta, sc, va, j, floor, k) for k in range(len(va[0][1]))] if va else [0.0]
                # joint: the validation fits of both blocks, weighted as the fit weighs them
                score = fits[0] if len(fits) == 1 else (fits[0] + self.loop_weight * fits[1]) / (1.0 + self.loop_weight)
                if score > best[0] or best[1] is None:
                    best = (score, theta, a, (fits[0], fits[1] if len(fits) > 1 else np.nan))
                if not va:
                    break
            _, coef[j], alpha[j], (self.validation_fit_[j], self.validation_fit_loop_[j]) = best
        self.coef_ = coef
        self.intercept_ = np.array([np.mean(np.concatenate([target(e, kind)[:, j] for e in train])) for j in range(nz)])
        self.alpha_ = alpha
        self.validation_rms_ = np.full(nz, np.nan)
        self.outputs_ = tuple(q.name for q in kind.z)
        self.output_filter_ = self.output_filter
        # the validity domain: every feature but the strokes themselves, whose level is no motion (a
        # stroke sensor's zero, a payload: no estimate reads it, so the validity does not either)
        levels = {f"stroke_{c}" for c in CORNERS}
        self.domain_features_ = tuple(f.name for f in front.features.features if f.name not in levels)
        return self

    def predict(self, experiment: Experiment | pd.DataFrame) -> np.ndarray:
        """The estimates as the spec's observer gives them: the linear map, then the output filter."""
        z = super().predict(experiment)
        if self.output_filter_ is None:
            return z
        if isinstance(experiment, Experiment):
            h = experiment.sample_time
        else:
            h = float(np.median(np.diff(experiment["time"].to_numpy(float))))
        return self.output_filter_.apply(z, h)



def mirror_map(width: int, odd: bool) -> np.ndarray:
    """(width, width / 2) map from one coefficient per axle and regressor entry to the four corners'
    (fl, fr, rl, rr blocks of :func:`band_features`): the right corner as the left one (``odd``: its
    negative)."""
    if width % 4:
        raise ValueError(f"modal-band: {width} regressor entries are not four corners alike")
    q = width // 4
    m = np.zeros((width, 2 * q))
    eye = np.eye(q)
    m[:q, :q], m[q:2 * q, :q] = eye, -eye if odd else eye
    m[2 * q:3 * q, q:], m[3 * q:, q:] = eye, -eye if odd else eye
    return m


def _mean_fit(theta: np.ndarray, scale: np.ndarray, parts: list[Part], j: int, floor: float, block: int = 0) -> float:
    """Mean fit [%] of output ``j`` over the validation parts, in their rows ``block`` (0: the band the
    fit is made in, or as scored for "joint"; 1: the controller's band of "joint"); an experiment
    whose first block hardly moves output ``j`` (below ``floor``) is left out."""
    fits = []
    for _, blocks in parts:
        wb, zb = blocks[block]
        z = zb[:, j]
        den = np.linalg.norm(z - z.mean())
        if np.sqrt(np.mean(blocks[0][1][:, j] ** 2)) < floor or den == 0:
            continue
        fits.append(100.0 * (1.0 - np.linalg.norm(z - (wb / scale) @ theta) / den))
    return float(np.mean(fits)) if fits else 0.0
