"""The observer spec in the binary form the C observer engine reads (``fmu_src/Observer/obs_resource.c``):
little-endian, no text parsing in C.

Layout: ``b"VSOBSERV"``, u32 version (1), u32 flags (0), u64 total size, the body, u32 CRC-32 (zlib) of
every byte before it. The body holds the dimensions, the input ranges, the corrections, the feature
front end (ops, argument indices, weights, lags, normalisation), the validity domain, the bound, the
output filter (its second-order sections and their unit initial state, :mod:`.output_filter`) and
the structure's block (one writer per structure type in :data:`STRUCTURES`, one C file per type).
The DVS structures run on the feature front end of their spec; the NSM reads lagged corrected inputs
as (input, lag) taps of a delay line (its prior, when it is a DVS structure, is nested and has the
front end); the state-space form gets its model inputs and y as lag-0 features and the mean wheel
speed as its schedule.
"""

from __future__ import annotations

import re
import struct
import zlib
from functools import lru_cache
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .corrections import AY, STEER, WHEELS, WheelRadiusCorrection
from .features import ON_FEATURES, OPS
from .signals import SensorKind
from .signals import kind as sensor_kind
from .spec import ObserverSpec, SpecError

MAGIC = b"VSOBSERV"
VERSION = 2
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


@dataclass(frozen=True)
class Front:
    """The program's feature front end: per feature (op index, argument indices, weights, lag), the
    feature names, and the normalisation of the lagged regressor."""

    names: list[str]
    features: list[tuple[int, list[int], list[float], int]]
    mean: list[float]
    scale: list[float]

    def write(self, w: Writer) -> None:
        w.u32(len(self.features))
        for op, args, weights, lag in self.features:
            w.u32(op, len(args), *args)
            w.u32(len(weights))
            if weights:
                w.f64(weights)
            w.i32(lag)
        w.u32(sum(lag + 1 for *_, lag in self.features))
        w.f64(self.mean)
        w.f64(self.scale)


EMPTY = Front([], [], [], [])


def _dvs_front(s: Mapping[str, Any], ports: list[str]) -> Front:
    """The DVS front end of ``s`` (port-name arguments mapped to the spec's input order)."""
    inputs = list(s["inputs"])
    if inputs != ports:
        raise SpecError(f"structure.inputs {inputs} differ from the spec's inputs {ports}")
    feats = s["features"]
    names = [f["name"] for f in feats]
    out = []
    for j, f in enumerate(feats):
        on_features = f["op"] in ON_FEATURES
        args = [names.index(a) if on_features else ports.index(a) for a in f["args"]]
        weights = list(f.get("weights", [])) if f["op"] in ("linear", "ratio", "filter", "digressive") else []
        out.append((OPS.index(f["op"]), args, [float(v) for v in weights], int(s["lags"][j])))
    return Front(names, out, list(s["normalisation"]["mean"]), list(s["normalisation"]["scale"]))


def _linear_block(w: Writer, s: Mapping[str, Any], nz: int) -> None:
    w.u32(nz)
    w.f64(np.asarray(s["coefficients"], float))
    w.f64(np.asarray(s["intercept"], float))


def _recursive(w: Writer, s: Mapping[str, Any], nz: int, front: Front, ports: list[str]) -> None:
    _linear_block(w, s, nz)
    ar = np.asarray(s["ar"], float).reshape(nz, -1)
    w.u32(ar.shape[1])
    w.f64(ar)


def _lpv(w: Writer, s: Mapping[str, Any], nz: int, front: Front, ports: list[str]) -> None:
    sched = s["schedule"]
    w.u32(len(sched))
    for sc in sched:
        w.u32(front.names.index(sc["feature"]), len(sc["knots"]))
        w.f64(sc["knots"])
    w.f64(np.asarray(s["coefficients"], float))
    w.f64(np.asarray(s["intercept"], float))


# ---- nsm: taps of the delay line of the corrected inputs (identify.nsm.strided_regressor) --------------

def _taps(kind: SensorKind, ports: list[str], nu: int, ny: int, stride: int) -> list[tuple[int, int]]:
    """(input index, lag) of each column of ``strided_regressor(.., nu, ny, stride)``: y then u, signal by
    signal, lags 0, stride, .., order * stride."""
    groups = [(ny, kind.y)] if kind.y else []
    return [(ports.index(p.name), stride * k) for order, sig in groups + [(nu, kind.u)] for p in sig
            for k in range(order + 1)]


def _nsm_front(s: Mapping[str, Any], ports: list[str]) -> Front:
    prior = s["prior"]
    return front_of(prior["structure"], ports) if prior["type"] == "structure" else EMPTY


def _nsm(w: Writer, s: Mapping[str, Any], nz: int, front: Front, ports: list[str]) -> None:
    kind = sensor_kind(s["sensor"])
    taps = _taps(kind, ports, int(s["nu"]), int(s["ny"]), int(s["stride"]))
    prior = s["prior"]
    ptaps = (_taps(kind, ports, int(prior["nu"]), int(prior["ny"]), int(prior["stride"]))
             if prior["type"] == "linear" else [])
    depth = 1 + max(lag for _, lag in taps + ptaps)
    points, values = np.asarray(s["points"], float), np.asarray(s["values"], float)
    kinds = {"none": 0, "linear": 1, "structure": 2}
    w.u32(nz, depth, len(taps), len(points), kinds[prior["type"]], len(ptaps))
    w.u32(*[v for tap in taps for v in tap])
    w.f64(s["normalisation"]["mean"])
    w.f64(np.asarray(s["normalisation"]["transform"], float))
    w.f64(s["gamma"])
    w.f64(s["epsilon"])
    w.f64(points)
    w.f64(values)
    if prior["type"] == "linear":
        w.u32(*[v for tap in ptaps for v in tap])
        w.f64(np.asarray(prior["coef"], float))
        w.f64(prior["intercept"])
    elif prior["type"] == "structure":
        write_structure(w, prior["structure"], nz, front, ports)


# ---- statespace: the model inputs and y as features (identify.statespace.input_matrix) -------------------

def _statespace_front(s: Mapping[str, Any], ports: list[str]) -> Front:
    kind = sensor_kind(s["sensor"])
    idx = {p.name: ports.index(p.name) for p in kind.inputs}
    wheels = [p.name for p in kind.u if p.name.startswith("wheel_speed_")]
    mean4 = (OPS.index("linear"), [idx[n] for n in wheels], [1.0 / len(wheels)] * len(wheels))
    if s["inputs"] == "raw":
        feats = [(OPS.index("input"), [idx[p.name]], []) for p in kind.u]
    else:
        fl, fr, rl, rr = (idx[f"wheel_speed_{c}"] for c in ("fl", "fr", "rl", "rr"))
        feats = [(OPS.index("input"), [idx[p.name]], []) for p in kind.u if p.name not in wheels]
        feats += [(OPS.index("linear"), [fl, fr], [-1.0, 1.0]), (OPS.index("linear"), [rl, rr], [-1.0, 1.0]), mean4]
    feats += [(OPS.index("input"), [idx[p.name]], []) for p in kind.y]
    feats_l = [(op, a, wt, 0) for op, a, wt in feats] + [(*mean4, -1)]
    n = len(feats)
    return Front([f"v{i}" for i in range(n)] + ["schedule"], feats_l, [0.0] * n, [1.0] * n)


def _statespace(w: Writer, s: Mapping[str, Any], nz: int, front: Front, ports: list[str]) -> None:
    obs, model = s["observer"], s["model"]
    a, b = np.asarray(model["A"], float), np.asarray(model["B"], float)
    pts = np.asarray(s["schedule"]["points"], float)
    w.u32(nz, a.shape[1], b.shape[2], front.names.index("schedule"), len(pts))
    w.f64(pts)
    for m in (a, b, model["c"], obs["A"], obs["B"], obs["C"], obs["D"]):
        w.f64(np.asarray(m, float))


Block = Callable[[Writer, Mapping[str, Any], int, Front, list[str]], None]

#: structure type -> (code in obs_structures.c, its front end, writer of its block)
STRUCTURES: dict[str, tuple[int, Callable[[Mapping[str, Any], list[str]], Front], Block]] = {
    "linear": (1, _dvs_front, lambda w, s, nz, front, ports: _linear_block(w, s, nz)),
    "recursive": (2, _dvs_front, _recursive),
    "lpv": (3, _dvs_front, _lpv),
    "nsm": (4, _nsm_front, _nsm),
    "statespace": (5, _statespace_front, _statespace),
}


def _type(s: Mapping[str, Any]) -> str:
    kind = str(s.get("type"))
    if kind not in STRUCTURES:
        raise SpecError(f"structure.type = {kind!r}: the observer FMU runs {', '.join(STRUCTURES)}")
    return kind


def front_of(s: Mapping[str, Any], ports: list[str]) -> Front:
    return STRUCTURES[_type(s)][1](s, ports)


def write_structure(w: Writer, s: Mapping[str, Any], nz: int, front: Front, ports: list[str]) -> None:
    code, _, block = STRUCTURES[_type(s)]
    w.u32(code)
    block(w, s, nz, front, ports)


def supported(spec: ObserverSpec) -> bool:
    return str(spec.structure.get("type")) in STRUCTURES


def _correction(w: Writer, c: WheelRadiusCorrection, ports: list[str], h: float) -> None:
    w.u32(1, *[ports.index(p) for p in WHEELS], ports.index(STEER), ports.index(AY) if AY in ports else NO_INDEX)
    w.u32(int(round(c.hold / h)))
    w.f64([c.steer_max, c.speed_min, c.ay_max, c.slip_max, h / c.time_constant, c.max_correction, c.radius])
    w.f64(c.initial)


def _output_filter(w: Writer, spec: ObserverSpec) -> None:
    """u32 number of sections (0: none), f64 sections[n][6] (b0 b1 b2 1 a1 a2), f64 initial[n][2]."""
    f = spec.output_filter
    if f is None:
        w.u32(0)
        return
    sos = f.sections(spec.sample_time)
    w.u32(len(sos))
    w.f64(sos)
    w.f64(f.initial_state(spec.sample_time))


ENGINE_HEADER = "Observer/obs_engine.h"
"""The engine's header, in ``fmu_src/``: where its size limits are set."""
_LIMIT = re.compile(r"#define\s+OBS_MAX_(\w+)\s+(?:(\d+)|\(\s*(\d+)[uU]?\s*<<\s*(\d+)\s*\))\s*(?:/\*.*\*/)?\s*")


@lru_cache(maxsize=1)
def engine_limits() -> dict[str, int]:
    """The C engine's size limits (``OBS_MAX_<NAME>``), read from its header in the installed FMU sources:
    the header is where they are set, so Python and C cannot disagree. Each is a decimal number or
    ``(N << M)``, with an optional comment; a define of another form is refused (naming the line)
    rather than read wrongly."""
    from vsensor.cosim.build import fmu_source_dir     # the installed FMU sources (at packaging only)
    text = (fmu_source_dir() / ENGINE_HEADER).read_text()
    out: dict[str, int] = {}
    for line in text.splitlines():
        if not line.lstrip().startswith("#define") or "OBS_MAX_" not in line:
            continue
        m = _LIMIT.fullmatch(line.strip())
        if not m:
            raise SpecError(f"fmu_src/{ENGINE_HEADER}: cannot read the limit {line.strip()!r} "
                            "(a decimal number or (N << M) expected)")
        out[m[1]] = int(m[2]) if m[2] is not None else int(m[3]) << int(m[4])
    return out


def check_limits(spec: ObserverSpec, front: Front) -> None:
    """Refuse a spec the engine cannot load, naming the size and its limit, before compiling. The engine
    checks these again, and the structure blocks' own sizes, as it loads the resource in
    fmi2Instantiate; :func:`vsensor.cosim.observer_fmu.package` instantiates the FMU it built once, so a
    block beyond the engine is refused there."""
    lim = engine_limits()
    sizes = [("inputs", len(spec.inputs), "IN"), ("outputs", len(spec.outputs), "OUT"),
             ("on-line corrections", len(spec.corrections), "CORR"), ("features", len(front.features), "FEAT"),
             ("regressor entries (features x lags)", sum(lag + 1 for *_, lag in front.features), "WIDTH"),
             ("domain quantities", len(spec.domain.names) if spec.domain else 0, "DOMAIN"),
             ("output-filter sections", len(spec.output_filter.sections(spec.sample_time)) if spec.output_filter else 0,
              "SOS")]
    for name, (_, args, weights, lag) in zip(front.names, front.features):
        sizes += [(f"arguments of feature {name!r}", len(args), "ARGS"),
                  (f"weights of feature {name!r}", len(weights), "ARGS"),
                  (f"lag + 1 of feature {name!r}", lag + 1, "RING")]
    for what, n, key in sizes:
        if n > lim[key]:
            raise SpecError(f"observer engine: {n} {what}, at most {lim[key]} (OBS_MAX_{key} in "
                            f"fmu_src/{ENGINE_HEADER})")


def resource_bytes(spec: ObserverSpec) -> bytes:
    """The binary resource of ``spec`` (raises :class:`SpecError` for a structure the engine lacks or a
    spec beyond its size limits, :func:`check_limits`)."""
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
    front = front_of(spec.structure, ports)
    check_limits(spec, front)
    front.write(w)
    names = front.names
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
    _output_filter(w, spec)
    write_structure(w, spec.structure, nz, front, ports)
    body = w.body()
    size, most = HEADER + len(body) + 4, engine_limits()["FILE"]
    if size > most:
        raise SpecError(f"observer engine: a resource of {size} bytes, at most {most} (OBS_MAX_FILE in "
                        f"fmu_src/{ENGINE_HEADER})")
    head = MAGIC + struct.pack("<IIQ", VERSION, 0, size)
    data = head + body
    return data + struct.pack("<I", zlib.crc32(data))
