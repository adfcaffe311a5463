"""A System saved to and loaded from an SSP 1.0 package (.ssp).

Layout written by :func:`save_ssp`:

- ``SystemStructure.ssd``: one ssd:System, one ssd:Component per instance
  (``source="resources/<fmu>"``), an ssd:Connection per connection (start =
  the output, end = the input), each instance's start values as an
  ssd:ParameterBinding holding an inline ssv:ParameterSet, and an
  ssd:DefaultExperiment (startTime, stopTime) whose annotation of type
  ``org.vsensor.cosim`` carries the communication step and the preferred cuts;
- ``resources/*.fmu``: the FMUs, once per file.

A component's connectors are its outputs and its *connected* inputs only:
fmpy.ssp.simulate_ssp drives every declared input connector (from 0 when
nothing feeds it), which would override an unconnected input's start value.
simulate_ssp also ignores ParameterBindings; :func:`ssp_parameter_set` gives
the ``parameter_set`` to pass to it.

:func:`load_ssp` treats the package as untrusted: members are checked before
extraction (see :mod:`vsensor.cosim.fmu_check`), the SSD is parsed without
entity expansion and validated against the SSP 1.0 schema shipped with fmpy,
component sources must stay inside the package, and every FMU is checked.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
import zipfile
from pathlib import Path, PurePosixPath
from urllib.parse import unquote, urlparse
from xml.etree import ElementTree as ET

import fmpy.ssp
from fmpy.ssp.ssd import Parameter, ParameterSet
from lxml import etree

from .fmu_check import safe_extract
from .system import Component, Connection, Port, System, Value, resolve, variable_type

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "vs": "urn:vsensor:cosim:1",
}
ANNOTATION_TYPE = "org.vsensor.cosim"
FMU_MIME = "application/x-fmu-sharedlibrary"
_SCHEMA_DIR = Path(fmpy.ssp.__file__).parent / "schema"

for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


class SspError(ValueError):
    """An SSP package cannot be written or read; the message names the element."""


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _value_text(kind: str, value: Value) -> str:
    if kind == "Boolean":
        return "true" if value else "false"
    if kind == "Real":
        return repr(float(value))
    return str(int(value)) if kind == "Integer" else str(value)


def _resource_names(system: System) -> dict[Path, str]:
    names: dict[Path, str] = {}
    for c in system.components:
        key = c.fmu.resolve()
        if key in names:
            continue
        stem, n = c.fmu.stem, 1
        name = f"resources/{stem}.fmu"
        while name in names.values():
            n += 1
            name = f"resources/{stem}_{n}.fmu"
        names[key] = name
    return names


def _ssd(system: System, sources: dict[Path, str]) -> ET.Element:
    rs = resolve(system)
    root = ET.Element(_q("ssd", "SystemStructureDescription"),
                      {"version": "1.0", "name": system.name, "generationTool": "vsensor"})
    sys_el = ET.SubElement(root, _q("ssd", "System"), {"name": system.name})
    elements = ET.SubElement(sys_el, _q("ssd", "Elements"))
    fed = {c.target for c in system.connections}
    for c in system.components:
        comp = ET.SubElement(elements, _q("ssd", "Component"), {
            "name": c.name, "type": FMU_MIME, "source": sources[c.fmu.resolve()],
            "implementation": "CoSimulation"})
        connectors = ET.SubElement(comp, _q("ssd", "Connectors"))
        for v in rs.models[c.name].modelVariables:
            wanted = v.causality == "output" or (v.causality == "input" and Port(c.name, v.name) in fed)
            if wanted and variable_type(v) != "String":
                con = ET.SubElement(connectors, _q("ssd", "Connector"),
                                    {"name": v.name, "kind": v.causality})
                ET.SubElement(con, _q("ssc", variable_type(v)))
        if not len(connectors):
            comp.remove(connectors)
        if c.start_values:
            binding = ET.SubElement(ET.SubElement(comp, _q("ssd", "ParameterBindings")),
                                    _q("ssd", "ParameterBinding"))
            pset = ET.SubElement(ET.SubElement(binding, _q("ssd", "ParameterValues")),
                                 _q("ssv", "ParameterSet"), {"version": "1.0", "name": c.name})
            params = ET.SubElement(pset, _q("ssv", "Parameters"))
            for name, value in c.start_values.items():
                kind = variable_type(rs.variables[c.name][name])
                p = ET.SubElement(params, _q("ssv", "Parameter"), {"name": name})
                ET.SubElement(p, _q("ssv", kind), {"value": _value_text(kind, value)})
    if system.connections:
        conns = ET.SubElement(sys_el, _q("ssd", "Connections"))
        for conn in system.connections:
            ET.SubElement(conns, _q("ssd", "Connection"), {
                "startElement": conn.source.instance, "startConnector": conn.source.variable,
                "endElement": conn.target.instance, "endConnector": conn.target.variable})
    exp = ET.SubElement(root, _q("ssd", "DefaultExperiment"), {
        "startTime": repr(float(system.start_time)), "stopTime": repr(float(system.stop_time))})
    ann = ET.SubElement(ET.SubElement(exp, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
                        {"type": ANNOTATION_TYPE})
    master = ET.SubElement(ann, _q("vs", "Master"), {"stepSize": repr(float(system.step_size))})
    for cut in system.preferred_cuts:
        ET.SubElement(master, _q("vs", "PreferredCut"), {
            "startElement": cut.source.instance, "startConnector": cut.source.variable,
            "endElement": cut.target.instance, "endConnector": cut.target.variable})
    return root


def save_ssp(system: System, path: str | os.PathLike[str]) -> Path:
    """Write the System (checked first) and its FMUs to an .ssp; return its path."""
    path = Path(path)
    sources = _resource_names(system)
    root = _ssd(system, sources)
    ET.indent(root)
    xml = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.part")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", xml)
        for fmu, name in sources.items():
            zf.write(fmu, name, compress_type=zipfile.ZIP_STORED)
    partial.replace(path)
    return path


# -- reading ---------------------------------------------------------------------------------

def _parse(file: Path, schema: str, what: str) -> etree._Element:
    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False,
                             huge_tree=False)
    try:
        tree = etree.parse(str(file), parser)
    except etree.XMLSyntaxError as e:
        raise SspError(f"{what}: not well-formed XML: {e}") from None
    xsd = etree.XMLSchema(file=str(_SCHEMA_DIR / schema))
    if not xsd.validate(tree):
        errors = "\n  ".join(f"line {e.line}: {e.message}" for e in list(xsd.error_log)[:10])
        raise SspError(f"{what}: does not validate against the SSP 1.0 schema:\n  {errors}")
    return tree.getroot()


def _inside(root: Path, uri: str, what: str) -> Path:
    """A relative URI of a file in the extracted package, refused if it points elsewhere."""
    parsed = urlparse(uri)
    rel = unquote(parsed.path)
    if parsed.scheme or parsed.netloc or parsed.fragment or "\\" in rel:
        raise SspError(f'{what}: source "{uri}" must be a relative path inside the package')
    parts = PurePosixPath(rel).parts
    if not parts or rel.startswith("/") or ".." in parts:
        raise SspError(f'{what}: source "{uri}" must be a relative path inside the package')
    target = (root / rel).resolve()
    if root.resolve() not in target.parents or not target.is_file():
        raise SspError(f'{what}: source "{uri}" is not a file of the package')
    return target


def _typed(p: etree._Element, what: str) -> Value:
    for kind in ("Real", "Integer", "Boolean", "String"):
        el = p.find(f"ssv:{kind}", NS)
        if el is not None:
            text = el.get("value")
            if kind == "Real":
                return float(text)
            if kind == "Integer":
                return int(text)
            if kind == "Boolean":
                return text.strip() in ("true", "1")
            return text
    raise SspError(f'{what}: parameter "{p.get("name")}" has an unsupported type '
                   "(only Real, Integer, Boolean, String)")


def _bindings(comp: etree._Element, root: Path, what: str) -> dict[str, Value]:
    values: dict[str, Value] = {}
    for b in comp.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        if b.find("ssd:ParameterMapping", NS) is not None:
            raise SspError(f"{what}: parameter mappings are not supported")
        sets = b.findall("ssd:ParameterValues/ssv:ParameterSet", NS)
        if b.get("source"):
            ssv = _inside(root, b.get("source"), what)
            sets.append(_parse(ssv, "SystemStructureParameterValues.xsd", f"{what}, {ssv.name}"))
        prefix = b.get("prefix") or ""
        for pset in sets:
            for p in pset.findall("ssv:Parameters/ssv:Parameter", NS):
                name = p.get("name")
                if prefix:
                    if not name.startswith(prefix):
                        raise SspError(f'{what}: parameter "{name}" lacks the prefix "{prefix}"')
                    name = name[len(prefix):]
                values[name] = _typed(p, what)
    return values


def _endpoints(el: etree._Element) -> tuple[Port, Port]:
    return (Port(el.get("startElement"), el.get("startConnector")),
            Port(el.get("endElement"), el.get("endConnector")))


def _connections(sys_el: etree._Element, kinds: dict[Port, str]) -> list[Connection]:
    out = []
    for el in sys_el.findall("ssd:Connections/ssd:Connection", NS):
        start, end = _endpoints(el)
        label = f'connection "{start} -> {end}"'
        if not el.get("startElement") or not el.get("endElement"):
            raise SspError(f"{label}: connections to the system's own connectors are not supported")
        if any(el.find(f"ssc:{t}", NS) is not None for t in
               ("LinearTransformation", "BooleanMappingTransformation",
                "IntegerMappingTransformation", "EnumerationMappingTransformation")):
            raise SspError(f"{label}: transformations on connections are not supported")
        if kinds.get(start) == "input" and kinds.get(end) == "output":
            start, end = end, start
        out.append(Connection(start, end))
    return out


def _cleanup_later(folder: Path) -> None:
    atexit.register(shutil.rmtree, folder, ignore_errors=True)


def load_ssp(path: str | os.PathLike[str], dest: str | os.PathLike[str] | None = None, *,
             step_size: float | None = None) -> System:
    """Read an .ssp (untrusted) into a System whose FMUs lie in dest.

    dest: where the package is extracted; by default a temporary folder removed at exit.
    step_size: used when the package has no org.vsensor.cosim annotation.
    """
    path = Path(path)
    if dest is None:
        dest = Path(tempfile.mkdtemp(prefix="vsensor-ssp-"))
        _cleanup_later(dest)
    root = safe_extract(path, dest)
    ssd_file = root / "SystemStructure.ssd"
    if not ssd_file.is_file():
        raise SspError(f"{path}: no SystemStructure.ssd")
    doc = _parse(ssd_file, "SystemStructureDescription.xsd", f"{path}: SystemStructure.ssd")
    sys_el = doc.find("ssd:System", NS)
    name = sys_el.get("name")
    for unsupported in ("ssd:Elements/ssd:System", "ssd:Elements/ssd:SignalDictionaryReference",
                        "ssd:SignalDictionaries", "ssd:Connectors"):
        if sys_el.find(unsupported, NS) is not None:
            raise SspError(f"{path}: {unsupported.split('/')[-1]} in the system is not supported")
    components, kinds = [], {}
    for comp in sys_el.findall("ssd:Elements/ssd:Component", NS):
        what = f'{path}: component "{comp.get("name")}"'
        if comp.get("type", FMU_MIME) != FMU_MIME:
            raise SspError(f'{what}: type "{comp.get("type")}" is not an FMU')
        if comp.get("implementation", "any") == "ModelExchange":
            raise SspError(f"{what}: model exchange is not supported")
        fmu = _inside(root, comp.get("source"), what)
        components.append(Component(comp.get("name"), fmu, _bindings(comp, root, what)))
        for con in comp.findall("ssd:Connectors/ssd:Connector", NS):
            kinds[Port(comp.get("name"), con.get("name"))] = con.get("kind")
    exp = doc.find("ssd:DefaultExperiment", NS)
    master = doc.find(f"ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation"
                      f"[@type='{ANNOTATION_TYPE}']/vs:Master", NS)
    if master is not None and step_size is None:
        step_size = float(master.get("stepSize"))
    if step_size is None:
        raise SspError(f"{path}: no communication step in the package: pass step_size")
    if exp is None or exp.get("stopTime") is None:
        raise SspError(f"{path}: no DefaultExperiment stopTime in the package")
    system = System(step_size=step_size, stop_time=float(exp.get("stopTime")),
                    start_time=float(exp.get("startTime", 0.0)), components=components,
                    connections=_connections(sys_el, kinds), name=name)
    if master is not None:
        system.preferred_cuts = [Connection(*_endpoints(el))
                                 for el in master.findall("vs:PreferredCut", NS)]
    resolve(system)
    return system


def ssp_parameter_set(system: System) -> ParameterSet:
    """The start values as the ``parameter_set`` argument of fmpy.ssp.simulate_ssp."""
    names = [c.name for c in system.components]
    for a in names:
        for b in names:
            if a != b and b.startswith(a):
                raise SspError(f'simulate_ssp matches parameters by name prefix: instance "{a}" '
                               f'would also take the parameters of "{b}"; rename one')
    rs = resolve(system)
    pset = ParameterSet(name=system.name)
    for c in system.components:
        for name, value in c.start_values.items():
            kind = variable_type(rs.variables[c.name][name])
            if kind == "String":
                raise SspError(f"{c.name}.{name}: simulate_ssp cannot set String values")
            pset.parameters.append(Parameter(name=f"{c.name}.{name}", type=kind, value=value))
    return pset
