"""The observer spec in the binary form the C observer engine reads (``fmu_src/Observer/obs_resource.c``):
little-endian, no text parsing in C.

Layout: ``b"VSOBSERV"``, u32 version (1), u32 flags (0), u64 total size, the body, u32 CRC-32 (zlib) of
every byte before it. The body holds the dimensions, the input ranges, the corrections, the feature
front end (ops, argument indices, weights, lags, normalisation), the validity domain, the bound and
the structure's block (one writer per structure type in :data:`STRUCTURES`, one C file per type).
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .corrections import AY, STEER, WHEELS, WheelRadiusCorrection
from .features import ON_FEATURES, OPS
from .spec import ObserverSpec, SpecError

MAGIC = b"VSOBSERV"
VERSION = 1
HEADER = 24
NO_INDEX = 0xFFFFFFFF
BOUND_TYPES = {None: 0, "constant": 1, "structure": 2}
DOMAIN_OF = {None: 0, "features": 1, "inputs": 2}


class Writer:
    """Little-endian fields appended to a buffer."""

    def __init__(self) -> None:
        self.parts: list[bytes] = []

    def u32(self, *v: int) -> None:
        self.parts.append(struct.pack(f"<{len(v)}I", *v))

    def i32(self, v: int) -> None:
        self.parts.append(struct.pack("<i", v))

    def f64(self, v: Sequence[float] | np.ndarray | float) -> None:
        a = np.atleast_1d(np.asarray(v, dtype="<f8")).ravel()
        if not np.all(np.isfinite(a)):
            raise SpecError("observer resource: non-finite value")
        self.parts.append(a.tobytes())

    def body(self) -> bytes:
        return b"".join(self.parts)


def _linear_block(w: Writer, s: Mapping[str, Any], nz: int) -> None:
    w.u32(nz)
    w.f64(np.asarray(s["coefficients"], float))
    w.f64(np.asarray(s["intercept"], float))


def _recursive(w: Writer, s: Mapping[str, Any], nz: int, names: Sequence[str]) -> None:
    _linear_block(w, s, nz)
    ar = np.asarray(s["ar"], float).reshape(nz, -1)
    w.u32(ar.shape[1])
    w.f64(ar)


def _lpv(w: Writer, s: Mapping[str, Any], nz: int, names: Sequence[str]) -> None:
    sched = s["schedule"]
    w.u32(len(sched))
    for sc in sched:
        w.u32(list(names).index(sc["feature"]), len(sc["knots"]))
        w.f64(sc["knots"])
    w.f64(np.asarray(s["coefficients"], float))
    w.f64(np.asarray(s["intercept"], float))


#: structure type -> (code in obs_structures.c, writer of its block)
STRUCTURES: dict[str, tuple[int, Callable[[Writer, Mapping[str, Any], int, Sequence[str]], None]]] = {
    "linear": (1, lambda w, s, nz, names: _linear_block(w, s, nz)),
    "recursive": (2, _recursive),
    "lpv": (3, _lpv),
}


def supported(spec: ObserverSpec) -> bool:
    return str(spec.structure.get("type")) in STRUCTURES


def _correction(w: Writer, c: WheelRadiusCorrection, ports: list[str], h: float) -> None:
    w.u32(1, *[ports.index(p) for p in WHEELS], ports.index(STEER), ports.index(AY) if AY in ports else NO_INDEX)
    w.u32(int(round(c.hold / h)))
    w.f64([c.steer_max, c.speed_min, c.ay_max, c.slip_max, h / c.time_constant, c.max_correction, c.radius])
    w.f64(c.initial)


def _frontend(w: Writer, s: Mapping[str, Any], ports: list[str]) -> list[str]:
    """The features (port-name arguments mapped to the spec's input order); returns the feature names."""
    inputs = list(s["inputs"])
    if inputs != ports:
        raise SpecError(f"structure.inputs {inputs} differ from the spec's inputs {ports}")
    feats = s["features"]
    names = [f["name"] for f in feats]
    w.u32(len(feats))
    for j, f in enumerate(feats):
        on_features = f["op"] in ON_FEATURES
        args = [names.index(a) if on_features else ports.index(a) for a in f["args"]]
        weights = list(f.get("weights", [])) if f["op"] in ("linear", "ratio", "filter", "digressive") else []
        w.u32(OPS.index(f["op"]), len(args), *args)
        w.u32(len(weights))
        if weights:
            w.f64(weights)
        w.i32(int(s["lags"][j]))
    width = sum(int(L) + 1 for L in s["lags"])
    w.u32(width)
    w.f64(s["normalisation"]["mean"])
    w.f64(s["normalisation"]["scale"])
    return names


def resource_bytes(spec: ObserverSpec) -> bytes:
    """The binary resource of ``spec`` (raises :class:`SpecError` for a structure the engine lacks)."""
    kind = str(spec.structure.get("type"))
    if kind not in STRUCTURES:
        raise SpecError(f"structure.type = {kind!r}: the observer FMU runs {', '.join(STRUCTURES)}")
    ports = [p.name for p in spec.inputs]
    nz = len(spec.outputs)
    w = Writer()
    w.u32(len(ports), nz)
    w.f64(spec.sample_time)
    for p in spec.inputs:
        w.f64([-1e300 if p.min is None else p.min, 1e300 if p.max is None else p.max])
    w.u32(len(spec.corrections))
    for c in spec.corrections:
        _correction(w, c, ports, spec.sample_time)
    names = _frontend(w, spec.structure, ports)
    d = spec.domain
    w.u32(DOMAIN_OF[d.of if d else None], len(d.names) if d else 0)
    if d:
        pool = names if d.of == "features" else ports
        w.u32(*[pool.index(n) for n in d.names])
        w.f64(d.min)
        w.f64(d.max)
    b = spec.bound
    w.u32(BOUND_TYPES[b.type if b else None])
    if b and b.type == "constant":
        w.f64(b.value)
    code, block = STRUCTURES[kind]
    w.u32(code)
    block(w, spec.structure, nz, names)
    body = w.body()
    head = MAGIC + struct.pack("<IIQ", VERSION, 0, HEADER + len(body) + 4)
    data = head + body
    return data + struct.pack("<I", zlib.crc32(data))
