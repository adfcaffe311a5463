"""From a source model description (modelDescription/<Model>.xml) to the FMU's
modelDescription.xml and the generated C tables (model_vars.h, model_vars.c).

The source XML is the one place where an FMU's variables are declared; see
modelDescription/README.md for what the build derives (guid, value
references, units, CoSimulation, LogCategories, ModelStructure).
"""

from __future__ import annotations

import copy
import hashlib
import math
import re
import uuid
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from xml.etree import ElementTree as ET

TYPES = ("Real", "Integer", "Boolean", "String")
CAUSALITIES = ("parameter", "calculatedParameter", "input", "output", "local", "independent")
VARIABILITIES = ("constant", "fixed", "tunable", "discrete", "continuous")
LOG_CATEGORIES = (
    ("logEvents", "Life-cycle events of the instance"),
    ("logStatusWarning", "Messages with status fmi2Warning"),
    ("logStatusDiscard", "Messages with status fmi2Discard"),
    ("logStatusError", "Messages with status fmi2Error"),
    ("logStatusFatal", "Messages with status fmi2Fatal"),
    ("logStatusPending", "Messages with status fmi2Pending"),
    ("logAll", "All messages"),
)
_GUID_NAMESPACE = uuid.UUID("6f0b3c52-6a1e-4f1e-9d8e-7c1a2b3c4d5e")
_C_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class ModelDescriptionError(ValueError):
    """A source model description breaks one of the rules of the build."""


@dataclass(frozen=True)
class Variable:
    """One ScalarVariable of a source model description."""

    name: str
    type: str
    causality: str
    variability: str
    start: str | None
    unit: str | None
    description: str
    value_reference: int
    index: int  # 1-based position in ModelVariables


@dataclass
class ModelSource:
    """A parsed source model description."""

    model_name: str
    path: Path
    root: ET.Element
    variables: list[Variable] = field(default_factory=list)

    def by_type(self, type_: str) -> list[Variable]:
        return [v for v in self.variables if v.type == type_]

    @property
    def outputs(self) -> list[Variable]:
        return [v for v in self.variables if v.causality == "output"]


def source_dir() -> Path:
    """The folder of the source model descriptions (installed as package data)."""
    return Path(str(resources.files("vsensor.modelDescription")))


def _default_variability(type_: str, causality: str) -> str:
    if causality in ("parameter", "calculatedParameter"):
        return "fixed"
    return "continuous" if type_ == "Real" else "discrete"


def load_source(model_name: str, directory: Path | None = None) -> ModelSource:
    """Parse and check modelDescription/<model_name>.xml."""
    path = (directory or source_dir()) / f"{model_name}.xml"
    if not path.is_file():
        raise ModelDescriptionError(f"{path}: no source model description for {model_name!r}")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelDescriptionError(f"{path}: not well-formed XML: {exc}") from exc
    if root.tag != "fmiModelDescription":
        raise ModelDescriptionError(f"{path}: root element is <{root.tag}>, not <fmiModelDescription>")
    if root.get("modelName") != model_name:
        raise ModelDescriptionError(
            f"{path}: modelName={root.get('modelName')!r} differs from the file name {model_name!r}")
    for forbidden in ("guid",):
        if root.get(forbidden) is not None:
            raise ModelDescriptionError(f"{path}: attribute {forbidden!r} is derived by the build; remove it")
    for child in ("CoSimulation", "ModelExchange", "UnitDefinitions", "LogCategories", "ModelStructure"):
        if root.find(child) is not None:
            raise ModelDescriptionError(f"{path}: <{child}> is derived by the build; remove it")
    mv = root.find("ModelVariables")
    if mv is None or len(mv) == 0:
        raise ModelDescriptionError(f"{path}: <ModelVariables> is missing or empty")
    src = ModelSource(model_name=model_name, path=path, root=root)
    counters = dict.fromkeys(TYPES, 0)
    seen: set[str] = set()
    for index, sv in enumerate(mv, start=1):
        where = f"{path}: variable #{index}"
        name = sv.get("name", "")
        if not _C_IDENT.match(name):
            raise ModelDescriptionError(f"{where}: name {name!r} is not a C identifier")
        where = f"{path}: variable {name!r}"
        if name in seen:
            raise ModelDescriptionError(f"{where}: declared twice")
        seen.add(name)
        if sv.get("valueReference") is not None:
            raise ModelDescriptionError(f"{where}: valueReference is derived by the build; remove it")
        if len(sv) != 1 or sv[0].tag not in TYPES:
            raise ModelDescriptionError(f"{where}: needs exactly one of <{'>, <'.join(TYPES)}>")
        typ = sv[0].tag
        causality = sv.get("causality", "local")
        if causality not in CAUSALITIES:
            raise ModelDescriptionError(f"{where}: causality {causality!r} is not one of {CAUSALITIES}")
        variability = sv.get("variability") or _default_variability(typ, causality)
        if variability not in VARIABILITIES:
            raise ModelDescriptionError(f"{where}: variability {variability!r} is not one of {VARIABILITIES}")
        if variability == "continuous" and typ != "Real":
            raise ModelDescriptionError(f"{where}: only Real variables can be continuous")
        _check_combination(where, typ, causality, variability, sv.get("initial"))
        start = sv[0].get("start")
        if causality in ("input", "parameter") and start is None:
            raise ModelDescriptionError(f"{where}: {causality} needs a start value")
        if causality in ("output", "calculatedParameter") and start is not None:
            raise ModelDescriptionError(f"{where}: {causality} is calculated and must not have a start value")
        if start is not None:
            _check_start(where, typ, start)
        if not sv.get("description"):
            raise ModelDescriptionError(f"{where}: needs a description")
        src.variables.append(Variable(
            name=name, type=typ, causality=causality, variability=variability, start=start,
            unit=sv[0].get("unit"), description=sv.get("description", ""),
            value_reference=counters[typ], index=index))
        counters[typ] += 1
    return src


#: The causality / variability combinations of FMI 2.0 (section 2.2.7) that the build supports:
#: no constants, no locals (a model's internals live in its C state) and no independent variable.
_ALLOWED = {
    "parameter": ("fixed", "tunable"),
    "calculatedParameter": ("fixed", "tunable"),
    "input": ("discrete", "continuous"),
    "output": ("discrete", "continuous"),
}


def _check_combination(where: str, typ: str, causality: str, variability: str, initial: str | None) -> None:
    allowed = _ALLOWED.get(causality)
    if allowed is None:
        raise ModelDescriptionError(f"{where}: causality {causality!r} is not supported (use one of {tuple(_ALLOWED)})")
    if variability not in allowed:
        raise ModelDescriptionError(
            f"{where}: a {causality} cannot have variability {variability!r} (allowed: {', '.join(allowed)})")
    expected = "calculated" if causality in ("output", "calculatedParameter") else None
    if initial is not None and initial != expected:
        raise ModelDescriptionError(f"{where}: initial={initial!r} is derived by the build "
                                    f"({expected or 'no initial attribute'} for a {causality}); remove it")


_INT32 = (-2**31, 2**31 - 1)
_INT_TEXT = re.compile(r"^[+-]?[0-9]+$")


def _check_start(where: str, typ: str, start: str) -> None:
    try:
        if typ == "Real":
            if not math.isfinite(float(start)):
                raise ValueError
        elif typ == "Integer":
            if not _INT_TEXT.match(start) or not _INT32[0] <= int(start) <= _INT32[1]:
                raise ValueError
        elif typ == "Boolean":
            if start not in ("true", "false"):
                raise ValueError
    except ValueError:
        raise ModelDescriptionError(f"{where}: start={start!r} is not a valid {typ}"
                                    + (" (a 32-bit integer)" if typ == "Integer" else "")) from None


def load_units() -> dict[str, ET.Element]:
    """The shared unit definitions, by name."""
    path = source_dir() / "units.xml"
    root = ET.parse(path).getroot()
    return {u.get("name", ""): u for u in root.findall("Unit")}


def render_model_description(src: ModelSource, source_files: list[str]) -> tuple[str, str]:
    """Return (guid, modelDescription.xml text) for the model."""
    units = load_units()
    root = copy.deepcopy(src.root)
    root.attrib = {"fmiVersion": "2.0", **{k: v for k, v in root.attrib.items() if k != "fmiVersion"}}
    root.set("guid", "{00000000-0000-0000-0000-000000000000}")
    root.set("variableNamingConvention", "flat")
    root.set("numberOfEventIndicators", "0")
    root.set("generationTool", "vsensor build")

    cs = ET.Element("CoSimulation", {
        "modelIdentifier": src.model_name,
        "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0",
        "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true",
        "providesDirectionalDerivative": "false",
    })
    sfs = ET.SubElement(cs, "SourceFiles")
    for f in source_files:
        ET.SubElement(sfs, "File", {"name": f})

    used = sorted({v.unit for v in src.variables if v.unit})
    missing = [u for u in used if u not in units]
    if missing:
        raise ModelDescriptionError(f"{src.path}: units {missing} are not defined in units.xml")
    ud = ET.Element("UnitDefinitions")
    for u in used:
        ud.append(copy.deepcopy(units[u]))

    lc = ET.Element("LogCategories")
    for name, desc in LOG_CATEGORIES:
        ET.SubElement(lc, "Category", {"name": name, "description": desc})

    mv = root.find("ModelVariables")
    assert mv is not None
    for sv, var in zip(mv, src.variables):
        attrs = {"name": var.name, "valueReference": str(var.value_reference)}
        for k in ("description",):
            if sv.get(k) is not None:
                attrs[k] = sv.get(k, "")
        attrs["causality"] = var.causality
        attrs["variability"] = var.variability
        if var.causality in ("output", "calculatedParameter"):
            attrs["initial"] = "calculated"
        elif sv.get("initial") is not None:
            attrs["initial"] = sv.get("initial", "")
        sv.attrib = attrs

    ms = ET.Element("ModelStructure")
    outs = ET.SubElement(ms, "Outputs")
    for v in src.outputs:
        ET.SubElement(outs, "Unknown", {"index": str(v.index), "dependencies": ""})
    iu = ET.SubElement(ms, "InitialUnknowns")
    for v in src.variables:
        if v.causality in ("output", "calculatedParameter"):
            ET.SubElement(iu, "Unknown", {"index": str(v.index)})

    # Order of children required by the schema.
    children = [c for c in list(root) if c.tag not in ("ModelVariables", "DefaultExperiment",
                                                       "TypeDefinitions", "VendorAnnotations")]
    if children:
        raise ModelDescriptionError(f"{src.path}: unexpected elements {[c.tag for c in children]}")
    order = [cs, ud, root.find("TypeDefinitions"), lc, root.find("DefaultExperiment"),
             root.find("VendorAnnotations"), mv, ms]
    for c in list(root):
        root.remove(c)
    for c in order:
        if c is not None:
            root.append(c)
    ET.indent(root, space="  ")

    # The guid is a hash of everything else: it changes with the interface,
    # the units, the start values and the source files, and only with them.
    text = ET.tostring(root, encoding="unicode")
    guid = "{" + str(uuid.uuid5(_GUID_NAMESPACE, hashlib.sha256(text.encode()).hexdigest())) + "}"
    root.set("guid", guid)
    xml = '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
    return guid, xml


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _c_start(var: Variable) -> str:
    if var.start is None:
        return {"Real": "0.0", "Integer": "0", "Boolean": "fmi2False", "String": '""'}[var.type]
    if var.type == "Real":
        return repr(float(var.start))
    if var.type == "Integer":
        return str(int(var.start))
    if var.type == "Boolean":
        return "fmi2True" if var.start == "true" else "fmi2False"
    return _c_string(var.start)


def render_vars_header(src: ModelSource, guid: str) -> str:
    lines = [
        f"/* Generated by vsensor build from modelDescription/{src.model_name}.xml: do not edit. */",
        "#ifndef MODEL_VARS_H",
        "#define MODEL_VARS_H",
        "",
        f'#define MODEL_IDENTIFIER "{src.model_name}"',
        f'#define MODEL_GUID "{guid}"',
    ]
    for typ, macro in zip(TYPES, ("VS_NR", "VS_NI", "VS_NB", "VS_NS")):
        lines.append(f"#define {macro} {len(src.by_type(typ))}")
    lines.append("")
    for v in src.variables:
        text = " ".join(v.description.split()).replace("*/", "* /")
        lines.append(f"#define VR_{v.name} {v.value_reference} /* {v.type} {v.causality}: {text} */")
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def render_vars_source(src: ModelSource) -> str:
    out = [
        f"/* Generated by vsensor build from modelDescription/{src.model_name}.xml: do not edit. */",
        '#include "vs_fmu.h"',
        "",
    ]
    for typ, tag, ctype in (("Real", "real", "fmi2Real"), ("Integer", "int", "fmi2Integer"),
                            ("Boolean", "bool", "fmi2Boolean"), ("String", "string", "char *const")):
        vs = src.by_type(typ)
        names = ", ".join(_c_string(v.name) for v in vs) or '""'
        caus = ", ".join(str(CAUSALITIES.index(v.causality)) for v in vs) or "0"
        var = ", ".join(str(VARIABILITIES.index(v.variability)) for v in vs) or "0"
        starts = ", ".join(_c_start(v) for v in vs) or _c_start(Variable("x", typ, "local", "", None, None, "", 0, 0))
        out.append(f"static const char *const {tag}_names[] = {{{names}}};")
        out.append(f"static const unsigned char {tag}_caus[] = {{{caus}}};")
        out.append(f"static const unsigned char {tag}_var[] = {{{var}}};")
        out.append(f"const VsVarTable vs_{tag}_vars = {{{tag}_names, {tag}_caus, {tag}_var}};")
        if typ == "String":
            out.append(f"const char *const vs_string_start[VS_NS + 1] = {{{starts}}};")
        else:
            out.append(f"const {ctype} vs_{tag}_start[{('VS_NR', 'VS_NI', 'VS_NB')[TYPES.index(typ)]} + 1] = {{{starts}}};")
        out.append("")
    return "\n".join(out)
