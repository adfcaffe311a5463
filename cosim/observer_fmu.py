"""Package an observer spec as an FMI 2.0 co-simulation FMU (``vsensor package SPEC --out X.fmu``).

The model description is generated from the spec (its inputs depend on it: ``ay`` only when the
observer was identified with it) as a source model description and fed to the same generator as
the other FMUs (:mod:`.model_description`), so the guid is a hash of it; it carries the spec's
SHA-256 and the description of the training data, so the guid derives from the spec's content.
The engine is ``fmu_src/Observer`` on the common FMI layer; the spec travels in
``resources/observer.bin`` (:mod:`vsensor.identify.observer_resource`).
"""

from __future__ import annotations

import hashlib
import shutil
import tempfile
from pathlib import Path
from xml.etree import ElementTree as ET

import fmpy

from vsensor.identify.observer_resource import resource_bytes
from vsensor.identify.spec import ObserverSpec, SpecError, bound_name

from .build import BuildError, _model_files, compile_binary, write_archive
from .master import instantiate_check
from .model_description import load_source, render_model_description, render_vars_header, render_vars_source

ENGINE = "Observer"
RESOURCE = "observer.bin"
DISPLAY_UNITS = {"rad": "deg", "rad/s": "deg/s", "m/s2": "g", "m/s": "km/h"}


def spec_digest(spec: ObserverSpec) -> str:
    return hashlib.sha256(spec.to_json(indent=None).encode()).hexdigest()


def training_summary(spec: ObserverSpec) -> str:
    t = spec.training
    exps = t.get("experiments", []) if isinstance(t, dict) else []
    dur = t.get("duration", {}) if isinstance(t, dict) else {}
    speed = t.get("speed_range") if isinstance(t, dict) else None
    parts = [f"{len(exps)} experiments"]
    if dur:
        parts.append(", ".join(f"{k} {float(v):.1f} s" for k, v in sorted(dur.items())))
    if speed:
        parts.append(f"speed {float(speed[0]) * 3.6:.0f} to {float(speed[1]) * 3.6:.0f} km/h")
    manoeuvres = sorted({str(e.get("manoeuvre")) for e in exps if isinstance(e, dict) and e.get("manoeuvre")})
    if manoeuvres:
        parts.append("manoeuvres " + ", ".join(manoeuvres))
    return "; ".join(parts)


def _real(parent: ET.Element, name: str, causality: str, unit: str, description: str, start: str | None) -> None:
    sv = ET.SubElement(parent, "ScalarVariable", {"name": name, "causality": causality,
                                                  "variability": "continuous" if causality == "input" else "discrete",
                                                  "description": description or name})
    attrs = {"unit": unit}
    if unit in DISPLAY_UNITS:
        attrs["displayUnit"] = DISPLAY_UNITS[unit]
    if start is not None:
        attrs["start"] = start
    ET.SubElement(sv, "Real", attrs)


def source_xml(spec: ObserverSpec) -> str:
    """The source model description (modelDescription/README.md rules) of the observer of ``spec``."""
    sel = spec.selection.get("selected", spec.structure.get("type"))
    desc = (f"Virtual sensor {spec.sensor} ({spec.structure.get('type')}, {sel}) sampled every "
            f"{spec.sample_time * 1e3:g} ms, identified on {training_summary(spec)}; spec sha256 {spec_digest(spec)}")
    root = ET.Element("fmiModelDescription", {"fmiVersion": "2.0", "modelName": spec.model_name,
                                              "description": desc, "author": "vsensor"})
    ET.SubElement(root, "DefaultExperiment", {"startTime": "0", "stopTime": "10",
                                              "stepSize": repr(float(spec.sample_time))})
    va = ET.SubElement(ET.SubElement(root, "VendorAnnotations"), "Tool", {"name": "vsensor"})
    obs = ET.SubElement(va, "Observer", {"sha256": spec_digest(spec), "sensor": spec.sensor,
                                         "structure": str(spec.structure.get("type")), "selected": str(sel)})
    ET.SubElement(obs, "Training", {"summary": training_summary(spec)})
    mv = ET.SubElement(root, "ModelVariables")
    for p in spec.inputs:
        rng = f" (plausible {p.min:g} .. {p.max:g} {p.unit})" if p.min is not None else ""
        _real(mv, p.name, "input", p.unit, (p.description or p.name) + rng, "0")
    for p in spec.outputs:
        _real(mv, p.name, "output", p.unit, p.description or p.name, None)
    for p in spec.outputs:
        b = spec.bound
        what = {"constant": "validation maximum of |error| (constant)", "structure": "pointwise error bound"}
        _real(mv, bound_name(p.name), "output", p.unit,
              f"Error bound of {p.name}: {what.get(b.type, '') if b else 'none (NaN)'}", None)
    sv = ET.SubElement(mv, "ScalarVariable", {"name": "valid", "causality": "output", "variability": "discrete",
                                              "description": "False while an input is implausible or a regressor "
                                                             "lies outside the identified domain"})
    ET.SubElement(sv, "Boolean")
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def stage(spec: ObserverSpec, root: Path) -> str:
    """Write sources/, resources/ and modelDescription.xml of the observer into ``root``; return the guid."""
    name = spec.model_name
    with tempfile.TemporaryDirectory(prefix="vsensor-md-") as md:
        (Path(md) / f"{name}.xml").write_text(source_xml(spec))
        src = load_source(name, Path(md))
    files = _model_files(ENGINE)
    sources = root / "sources"
    sources.mkdir(parents=True, exist_ok=True)
    for f in files:
        shutil.copy2(f, sources / f.name)
    c_files = sorted([f.name for f in files if f.suffix == ".c"] + ["model_vars.c"])
    guid, xml = render_model_description(src, c_files)
    (sources / "model_vars.h").write_text(render_vars_header(src, guid))
    (sources / "model_vars.c").write_text(render_vars_source(src))
    (root / "modelDescription.xml").write_text(xml)
    (root / "resources").mkdir(exist_ok=True)
    (root / "resources" / RESOURCE).write_bytes(resource_bytes(spec))
    return guid


def package(spec: ObserverSpec | str | Path, out: str | Path, cc: str | None = None) -> Path:
    """Build the observer FMU of ``spec`` (a spec or its JSON file) at ``out`` (``<model_name>.fmu``), and
    instantiate it once first: an FMU that does not load (a resource beyond what the engine holds) raises
    :class:`SpecError` with the engine's messages and nothing is written."""
    if not isinstance(spec, ObserverSpec):
        spec = ObserverSpec.load(spec)
    out = Path(out)
    if out.suffix != ".fmu":
        raise BuildError(f"--out {out}: the FMU file name must end in .fmu")
    with tempfile.TemporaryDirectory(prefix=f"vsensor-{spec.model_name}-") as tmp:
        root = Path(tmp)
        guid = stage(spec, root)
        compile_binary(spec.model_name, root / "sources", root / "binaries" / fmpy.platform / f"{spec.model_name}.so",
                       cc)
        try:     # the engine checks every size of the resource as it loads it: load it once here
            instantiate_check(root, spec.model_name, guid)
        except RuntimeError as e:    # it compiled: the engine refuses the spec (or the binary did not load)
            raise SpecError(f"{out}: not written, the packaged observer does not load:\n{e}") from None
        write_archive(spec.model_name, root, out)
    return out


def package_or_reuse(spec_path: str | Path, out: str | Path, cc: str | None = None) -> tuple[Path, bool]:
    """:func:`package` the spec file ``spec_path`` at ``out`` unless the FMU there was packaged from the
    same spec with the same engine, generator and compiler (recorded in ``<out>.build.json``);
    returns the FMU and whether it was reused."""
    from vsensor.identify import observer_resource
    from .build import build_inputs_hash, make_or_reuse
    spec_path, out = Path(spec_path), Path(out)
    h = hashlib.sha256(spec_path.read_bytes())
    h.update(build_inputs_hash(ENGINE, cc).encode())
    for f in (Path(__file__), Path(observer_resource.__file__)):
        h.update(f.read_bytes())
    out.parent.mkdir(parents=True, exist_ok=True)
    return out, make_or_reuse(out, h.hexdigest(), lambda: package(spec_path, out, cc))


def example_spec(sensor: str = "yaw-rate", structure: str = "linear", order: int = 10, seed: int = 0) -> ObserverSpec:
    """A spec of ``structure`` with random coefficients and no training data (for conformance
    tests and benchmarks of the FMU, not an estimator): the turn features and the wheel-radius
    correction (yaw rate) or the physics features with their filters (modal) as identify makes them, a stable autoregressive part for
    ``recursive``, three speed knots for ``lpv``; ``nsm``: ``order`` x 100 points of NSMEstimator's default
    regressor (nu = ny = 2, stride 10) and ridge prior (orders 10, stride 2); ``statespace``: the yaw-rate
    states at four speeds, stable."""
    import numpy as np

    from vsensor.identify.features import modal_features, yaw_features
    from vsensor.identify.frontend import Frontend
    from vsensor.identify.lpv import with_speed
    from vsensor.identify.select import default_corrections
    from vsensor.identify.signals import MODAL, kind
    from vsensor.identify.spec import Domain, ErrorBound, ports_of

    k = kind(sensor)
    if structure in ("nsm", "statespace"):
        return _example_raw(k, structure, order, seed)
    feats = modal_features(k) if k.name == MODAL.name else yaw_features(k)
    if structure == "lpv":
        feats = with_speed(feats)
    rng = np.random.default_rng(seed)
    front = Frontend.for_kind(k, feats, order, order)
    front = front.with_normalisation(rng.normal(0.0, 0.1, front.width), rng.uniform(0.5, 2.0, front.width))
    inputs, outputs = ports_of(k)
    nz, p = len(outputs), front.width
    head = {"type": structure, "outputs": [o.name for o in outputs], **front.to_dict(), "alpha": [1.0] * nz}
    if structure == "lpv":
        knots = [5.0, 15.0, 30.0]
        body = {"coefficients": rng.normal(0, 0.01, (nz, 3, p)).tolist(), "intercept": rng.normal(0, 0.01, (nz, 3)).tolist(),
                "schedule": [{"feature": "speed", "knots": knots}]}
    else:
        body = {"coefficients": rng.normal(0, 0.01, (nz, p)).tolist(), "intercept": rng.normal(0, 0.01, nz).tolist()}
        if structure == "recursive":
            body["ar"] = [[0.6, -0.2]] * nz
    names = list(feats.names)
    domain = Domain("features", tuple(names), tuple([-1e3] * len(names)), tuple([1e3] * len(names)))
    spec = ObserverSpec(k.name, k.model_name, 0.005, inputs, outputs, {**head, **body}, default_corrections(k),
                        domain, ErrorBound("constant", tuple([0.01] * nz)),
                        {"experiments": [], "duration": {}, "note": "example spec: random coefficients"},
                        {"selected": f"example {structure}"})
    return ObserverSpec.from_dict(spec.to_dict())


def _example_raw(k, structure: str, order: int, seed: int) -> ObserverSpec:
    """The example specs of the structures on the raw inputs (see :func:`example_spec`)."""
    import numpy as np

    from vsensor.identify.select import default_corrections
    from vsensor.identify.spec import Domain, ErrorBound, ports_of

    rng = np.random.default_rng(seed)
    inputs, outputs = ports_of(k)
    nz, nu, ny = len(outputs), len(k.u), len(k.y)
    if structure == "nsm":
        dim, pdim, n = nu * 3 + ny * 3, nu * 11 + ny * 11, 100 * order
        s: dict = {"type": "nsm", "sensor": k.name, "nu": 2, "ny": 2 if ny else 0, "stride": 10, "norm": "euclidean",
                   "normalisation": {"mean": rng.normal(0, 1, dim).tolist(), "transform": np.diag(rng.uniform(0.5, 2, dim)).tolist()},
                   "prior": {"type": "linear", "nu": 10, "ny": 10 if ny else 0, "stride": 2,
                             "coef": rng.normal(0, 0.01, (nz, pdim)).tolist(), "intercept": [0.0] * nz},
                   "gamma": [0.1] * nz, "epsilon": [0.01] * nz,
                   "points": rng.normal(0, 1, (n, dim)).tolist(), "values": rng.normal(0, 0.1, (n, nz)).tolist()}
        bound = ErrorBound("structure", tuple([0.05] * nz))
    else:
        nx, p, m = len(k.states), 4, nu
        a = np.array([0.9 * np.eye(nx) + rng.normal(0, 0.01, (nx, nx)) for _ in range(p)])
        b = rng.normal(0, 0.01, (p, nx, m))
        s = {"type": "statespace", "sensor": k.name, "inputs": "raw", "states": list(k.states),
             "schedule": {"signal": "mean wheel speed", "unit": "rad/s", "points": [20.0, 50.0, 80.0, 110.0]},
             "model": {"A": a.tolist(), "B": b.tolist(), "c": rng.normal(0, 0.01, (p, nx)).tolist()},
             "observer": {"A": a.tolist(), "B": rng.normal(0, 0.01, (p, nx, m + ny + 1)).tolist(),
                          "C": rng.normal(0, 1, (p, nz, nx)).tolist(), "D": rng.normal(0, 0.01, (p, nz, m + ny + 1)).tolist()}}
        bound = ErrorBound("constant", tuple([0.01] * nz))
    names = tuple(p.name for p in inputs)
    domain = Domain("inputs", names, tuple([-1e3] * len(names)), tuple([1e3] * len(names)))
    spec = ObserverSpec(k.name, k.model_name, 0.005, inputs, outputs, s, default_corrections(k), domain, bound,
                        {"experiments": [], "duration": {}, "note": "example spec: random coefficients"},
                        {"selected": f"example {structure}"})
    return ObserverSpec.from_dict(spec.to_dict())
