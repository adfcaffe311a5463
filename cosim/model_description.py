"""From a source model description (modelDescription/<Model>.xml) to the FMU's
modelDescription.xml and the generated C tables (model_vars.h, model_vars.c).

The source XML is the one place where an FMU's variables are declared; see
modelDescription/README.md for what the build derives (guid, value
references, units, CoSimulation, LogCategories, ModelStructure, version and
generation time) and for the three things a source declares once for every
consumer: enumerations (a C enum in model_vars.h, a Python IntEnum through
vsensor.cosim.enums), parameter groups shared by several FMUs (a
``<ParameterGroup ref="..."/>`` expanded from modelDescription/<group>.xml)
and parameter ranges (``min``/``max``, strict with ``minExclusive``/
``maxExclusive``, checked by generated C code before model_initialize).
"""

from __future__ import annotations

import copy
import hashlib
import math
import os
import re
import time
import uuid
from dataclasses import dataclass, field
from importlib import metadata, resources
from pathlib import Path
from xml.etree import ElementTree as ET

TYPES = ("Real", "Integer", "Boolean", "String")
#: The element a ScalarVariable may hold: the four types, and an Enumeration (stored as an Integer).
ELEMENTS = TYPES + ("Enumeration",)
#: Author written into every model description that does not name its own.
AUTHOR = "vsensor project"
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
    #: the Enumeration's declaredType (type is then "Integer", as the FMI API exchanges it)
    declared_type: str | None = None
    #: declared range (min, max; None where open) and whether each bound is strict
    minimum: str | None = None
    maximum: str | None = None
    min_exclusive: bool = False
    max_exclusive: bool = False


@dataclass(frozen=True)
class EnumItem:
    name: str
    value: int
    description: str


@dataclass(frozen=True)
class Enumeration:
    """A <SimpleType> with an <Enumeration> of named items."""

    name: str
    description: str
    items: tuple[EnumItem, ...]

    @property
    def c_prefix(self) -> str:
        """FaultType -> FAULT_TYPE (the items are FAULT_TYPE_<ITEM> in C)."""
        return re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", self.name).upper()


@dataclass
class ModelSource:
    """A parsed source model description."""

    model_name: str
    path: Path
    root: ET.Element
    variables: list[Variable] = field(default_factory=list)
    enumerations: dict[str, Enumeration] = field(default_factory=dict)
    #: parameter groups expanded into ModelVariables: group name -> variable names in order
    groups: dict[str, tuple[str, ...]] = field(default_factory=dict)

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
    for forbidden in ("guid", "version", "generationDateAndTime", "generationTool"):
        if root.get(forbidden) is not None:
            raise ModelDescriptionError(f"{path}: attribute {forbidden!r} is derived by the build; remove it")
    _check_default_experiment(path, root.find("DefaultExperiment"))
    for child in ("CoSimulation", "ModelExchange", "UnitDefinitions", "LogCategories", "ModelStructure"):
        if root.find(child) is not None:
            raise ModelDescriptionError(f"{path}: <{child}> is derived by the build; remove it")
    mv = root.find("ModelVariables")
    if mv is None or len(mv) == 0:
        raise ModelDescriptionError(f"{path}: <ModelVariables> is missing or empty")
    src = ModelSource(model_name=model_name, path=path, root=root)
    src.groups = _expand_groups(path, mv, directory)
    src.enumerations = _load_enumerations(path, root.find("TypeDefinitions"))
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
        if len(sv) != 1 or sv[0].tag not in ELEMENTS:
            raise ModelDescriptionError(f"{where}: needs exactly one of <{'>, <'.join(ELEMENTS)}>")
        typ = "Integer" if sv[0].tag == "Enumeration" else sv[0].tag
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
        declared = _check_enumeration(where, sv[0], causality, start, src.enumerations)
        var = Variable(
            name=name, type=typ, causality=causality, variability=variability, start=start,
            unit=sv[0].get("unit"), description=sv.get("description", ""),
            value_reference=counters[typ], index=index, declared_type=declared,
            minimum=sv[0].get("min"), maximum=sv[0].get("max"),
            min_exclusive=_flag(where, sv[0], "minExclusive"),
            max_exclusive=_flag(where, sv[0], "maxExclusive"))
        _check_range(where, var)
        src.variables.append(var)
        counters[typ] += 1
    used = {v.declared_type for v in src.variables}
    unused = [e for e in src.enumerations if e not in used]
    if unused:
        raise ModelDescriptionError(f"{path}: enumeration types {unused} are declared but no variable uses them")
    return src


def _expand_groups(path: Path, mv: ET.Element, directory: Path | None) -> dict[str, tuple[str, ...]]:
    """Replace every <ParameterGroup ref="g"/> in ModelVariables by the variables of
    <g>.xml (looked up beside the source, then among the packaged descriptions)."""
    groups: dict[str, tuple[str, ...]] = {}
    for k, child in reversed(list(enumerate(mv))):
        if child.tag != "ParameterGroup":
            continue
        ref = child.get("ref", "")
        if not _C_IDENT.match(ref):
            raise ModelDescriptionError(f"{path}: <ParameterGroup ref={ref!r}> does not name a group")
        if ref in groups:
            raise ModelDescriptionError(f"{path}: parameter group {ref!r} included twice")
        members = load_group(ref, directory)
        mv.remove(child)
        for j, sv in enumerate(members):
            mv.insert(k + j, copy.deepcopy(sv))
        groups[ref] = tuple(sv.get("name", "") for sv in members)
    return dict(reversed(list(groups.items())))


def load_group(name: str, directory: Path | None = None) -> list[ET.Element]:
    """The ScalarVariables of the shared parameter group modelDescription/<name>.xml."""
    candidates = [d / f"{name}.xml" for d in (directory, source_dir()) if d is not None]
    path = next((p for p in candidates if p.is_file()), None)
    if path is None:
        raise ModelDescriptionError(f"parameter group {name!r}: no {name}.xml in {', '.join(map(str, candidates))}")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelDescriptionError(f"{path}: not well-formed XML: {exc}") from exc
    if root.tag != "ParameterGroup" or root.get("name") != name:
        raise ModelDescriptionError(f'{path}: root must be <ParameterGroup name="{name}">')
    members = list(root)
    bad = [sv.get("name") for sv in members if sv.tag != "ScalarVariable" or sv.get("causality") != "parameter"]
    if not members or bad:
        raise ModelDescriptionError(f"{path}: a parameter group holds parameters only (not {bad})")
    return members


def group_parameters(name: str) -> tuple[str, ...]:
    """The names of the parameters of a shared group, in their order (e.g. the damper map)."""
    return tuple(sv.get("name", "") for sv in load_group(name))


def _load_enumerations(path: Path, td: ET.Element | None) -> dict[str, Enumeration]:
    out: dict[str, Enumeration] = {}
    for st in (td if td is not None else []):
        name = st.get("name", "")
        where = f"{path}: SimpleType {name!r}"
        en = st.find("Enumeration")
        if st.tag != "SimpleType" or len(st) != 1 or en is None:
            raise ModelDescriptionError(f"{where}: only <SimpleType> with one <Enumeration> is supported")
        if not _C_IDENT.match(name) or name in out:
            raise ModelDescriptionError(f"{where}: the name must be a unique C identifier")
        items: list[EnumItem] = []
        for it in en:
            iname, value = it.get("name", ""), it.get("value", "")
            if it.tag != "Item" or not re.match(r"^[a-z][a-z0-9_]*$", iname):
                raise ModelDescriptionError(f"{where}: item {iname!r} must be <Item> named in lower_snake_case")
            if not _INT_TEXT.match(value) or not _INT32[0] <= int(value) <= _INT32[1]:
                raise ModelDescriptionError(f"{where}: item {iname!r} has value {value!r}, not a 32-bit integer")
            if not it.get("description"):
                raise ModelDescriptionError(f"{where}: item {iname!r} needs a description")
            items.append(EnumItem(iname, int(value), it.get("description", "")))
        if not items:
            raise ModelDescriptionError(f"{where}: has no items")
        for attr in ("name", "value"):
            seen = [getattr(i, attr) for i in items]
            if len(set(seen)) != len(seen):
                raise ModelDescriptionError(f"{where}: two items with the same {attr}")
        out[name] = Enumeration(name, st.get("description", ""), tuple(items))
    return out


def _check_enumeration(where: str, el: ET.Element, causality: str, start: str | None,
                       enumerations: dict[str, Enumeration]) -> str | None:
    if el.tag != "Enumeration":
        return None
    declared = el.get("declaredType", "")
    if declared not in enumerations:
        raise ModelDescriptionError(f"{where}: declaredType {declared!r} is not a SimpleType of this description")
    if causality != "parameter":
        raise ModelDescriptionError(f"{where}: Enumeration variables are parameters here (the check is generated)")
    if el.get("min") is not None or el.get("max") is not None:
        raise ModelDescriptionError(f"{where}: an Enumeration's range is its items; remove min/max")
    values = [i.value for i in enumerations[declared].items]
    if start is not None and int(start) not in values:
        raise ModelDescriptionError(f"{where}: start={start} is not an item of {declared} ({values})")
    return declared


def _flag(where: str, el: ET.Element, attr: str) -> bool:
    value = el.get(attr)
    if value not in (None, "true", "false"):
        raise ModelDescriptionError(f"{where}: {attr}={value!r} is not true or false")
    return value == "true"


def _check_range(where: str, v: Variable) -> None:
    """min/max: on Real and Integer parameters only (the generated C check enforces them at
    initialisation); the start must lie in the range; a strict bound needs the bound."""
    if v.minimum is None and v.maximum is None and not (v.min_exclusive or v.max_exclusive):
        return
    if v.causality != "parameter" or v.type not in ("Real", "Integer"):
        raise ModelDescriptionError(f"{where}: min/max are declared on Real and Integer parameters only "
                                    "(they are enforced, not advisory)")
    for bound, strict, attr in ((v.minimum, v.min_exclusive, "min"), (v.maximum, v.max_exclusive, "max")):
        if strict and bound is None:
            raise ModelDescriptionError(f"{where}: {attr}Exclusive without {attr}")
        if bound is not None:
            _check_start(f"{where} ({attr})", v.type, bound)
    lo = float(v.minimum) if v.minimum is not None else -math.inf
    hi = float(v.maximum) if v.maximum is not None else math.inf
    if not lo <= hi:
        raise ModelDescriptionError(f"{where}: min={v.minimum} exceeds max={v.maximum}")
    if v.start is not None and _violated(v, float(v.start)):
        raise ModelDescriptionError(f"{where}: start={v.start} {_rule_text(v)}")


def _violated(v: Variable, x: float) -> bool:
    if v.minimum is not None and not (x > float(v.minimum) if v.min_exclusive else x >= float(v.minimum)):
        return True
    return v.maximum is not None and not (x < float(v.maximum) if v.max_exclusive else x <= float(v.maximum))


def _rule_text(v: Variable) -> str:
    """What the generated check says: 'must be > 0', 'must lie in [0, 1)'."""
    if v.minimum is not None and v.maximum is not None:
        return (f"must lie in {'(' if v.min_exclusive else '['}{_num(v.minimum)}, "
                f"{_num(v.maximum)}{')' if v.max_exclusive else ']'}")
    if v.minimum is not None:
        return f"must be {'>' if v.min_exclusive else '>='} {_num(v.minimum)}"
    return f"must be {'<' if v.max_exclusive else '<='} {_num(v.maximum)}"


def _num(text: str | None) -> str:
    return f"{float(text or 0):g}"


def _check_default_experiment(path: Path, de: ET.Element | None) -> None:
    if de is None:
        return
    for attr in ("startTime", "stopTime", "stepSize", "tolerance"):
        value = de.get(attr)
        try:
            ok = value is None or (math.isfinite(float(value)) and (attr == "startTime" or float(value) > 0))
        except ValueError:
            ok = False
        if not ok:
            raise ModelDescriptionError(f"{path}: DefaultExperiment {attr}={value!r} is not a finite number"
                                        + (" > 0" if attr != "startTime" else ""))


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


def package_version() -> str:
    """The installed vsensor's version (written into every model description)."""
    try:
        return metadata.version("vsensor")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def generation_time() -> str:
    """generationDateAndTime: SOURCE_DATE_EPOCH when set (reproducible builds), else now (UTC).
    It is not part of the guid hash, so the guid does not change from one build to the next."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    try:
        seconds = int(epoch) if epoch else int(time.time())
    except ValueError:
        raise ModelDescriptionError(f"SOURCE_DATE_EPOCH={epoch!r} is not an integer number of seconds") from None
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(seconds))


def render_model_description(src: ModelSource, source_files: list[str]) -> tuple[str, str]:
    """Return (guid, modelDescription.xml text) for the model."""
    units = load_units()
    root = copy.deepcopy(src.root)
    root.attrib = {"fmiVersion": "2.0", **{k: v for k, v in root.attrib.items() if k != "fmiVersion"}}
    root.set("guid", "{00000000-0000-0000-0000-000000000000}")
    root.set("author", root.get("author") or AUTHOR)
    root.set("version", package_version())
    root.set("variableNamingConvention", "flat")
    root.set("numberOfEventIndicators", "0")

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
        for source_only in ("minExclusive", "maxExclusive"):   # FMI has inclusive bounds only
            sv[0].attrib.pop(source_only, None)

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
    root.set("generationTool", "vsensor build")
    root.set("generationDateAndTime", generation_time())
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
    for en in src.enumerations.values():
        lines += ["", f"/* {en.name}: {_comment(en.description)} */", "typedef enum {"]
        lines += [f"    {en.c_prefix}_{i.name.upper()} = {i.value},  /* {_comment(i.description)} */"
                  for i in en.items]
        lines.append(f"}} {en.name};")
    for group, names in src.groups.items():
        lines += ["", f"/* Parameter group {group} (modelDescription/{group}.xml), in its order. */",
                  f"#define VS_GROUP_{group.upper()}_N {len(names)}",
                  f"#define VS_GROUP_{group.upper()} {{{', '.join('VR_' + n for n in names)}}}"]
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def _comment(text: str) -> str:
    return " ".join(text.split()).replace("*/", "* /")


def render_parameter_checks(src: ModelSource) -> str:
    """vs_check_parameters(): the ranges and enumerations of the parameters, as declared.
    The FMI layer calls it before model_initialize; the first violation is the error."""
    out = ["/* The parameter checks declared in the model description (min/max, minExclusive/",
           " * maxExclusive, Enumeration items); called by the FMI layer before model_initialize. */",
           "fmi2Status vs_check_parameters(VsInstance *c)", "{",
           "    int vr;",
           "    for (vr = 0; vr < VS_NR; vr++)   /* every Real parameter is finite */",
           "        if (vs_real_vars.causality[vr] == VS_CAUS_PARAMETER && !isfinite(c->st.r[vr]))",
           '            return vs_error(c, "parameter %s = %g must be finite", vs_real_vars.name[vr], c->st.r[vr]);']
    body: list[str] = []
    for v in src.variables:
        if v.causality != "parameter":
            continue
        if v.declared_type is not None:
            en = src.enumerations[v.declared_type]
            cases = " ".join(f"case {en.c_prefix}_{i.name.upper()}:" for i in en.items)
            names = ", ".join(f"{i.value} ({i.name})" for i in en.items)
            body += [f"    switch (I({v.name})) {{",
                     f"    {cases} break;",
                     f'    default: return vs_error(c, "parameter {v.name} = %d is not one of {names}",',
                     f"                             (int)I({v.name}));", "    }"]
        elif v.minimum is not None or v.maximum is not None:
            acc, fmt, cast = ("R", "%g", "") if v.type == "Real" else ("I", "%d", "(int)")
            conds = []
            for bound, strict, op in ((v.minimum, v.min_exclusive, (">", ">=")),
                                      (v.maximum, v.max_exclusive, ("<", "<="))):
                if bound is not None:
                    lit = repr(float(bound)) if v.type == "Real" else str(int(bound))
                    conds.append(f"{acc}({v.name}) {op[0] if strict else op[1]} {lit}")
            body.append(f"    if (!({' && '.join(conds)}))")
            body.append(f'        return vs_error(c, "parameter {v.name} = {fmt} {_rule_text(v)}", '
                        f"{cast}{acc}({v.name}));")
    out += body + ["    return fmi2OK;", "}", ""]
    return "\n".join(out)


def render_vars_source(src: ModelSource) -> str:
    out = [
        f"/* Generated by vsensor build from modelDescription/{src.model_name}.xml: do not edit. */",
        "#include <math.h>",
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
    out.append(render_parameter_checks(src))
    return "\n".join(out)
