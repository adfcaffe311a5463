"""The identification chain on the built-in defaults, the demo's stages: collect the campaign,
identify the three observer specs (yaw rate with and without ay, modal velocities) and score each
on the held-out test experiments. Each stage reuses what an earlier run left when it is up to date
(collect by experiment digest, a spec while the dataset index it was identified from is unchanged)."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Collection
from concurrent.futures import as_completed
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from . import alternatives, forked
from .collect import collect, fmu_signature
from .dataset import INDEX, Dataset
from .design import default_design
from .evaluate import comparison, to_markdown
from .report import evaluate_specs
from .select import candidate_table, identify_structures
from .spec import ObserverSpec
from .signals import MODAL, YAW_RATE, YAW_RATE_NO_AY, SensorKind

SENSORS: tuple[SensorKind, ...] = (YAW_RATE, YAW_RATE_NO_AY, MODAL)


@dataclass(frozen=True)
class ChainResult:
    dataset: Dataset
    specs: dict[str, Path]
    comparisons: dict[str, pd.DataFrame]


def _data_digest(data_dir: Path) -> str:
    """A hash of the dataset's index and metadata files (what a spec was identified from)."""
    h = hashlib.sha256()
    for p in sorted(data_dir.glob("*.json")):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _up_to_date(product: Path, record: Path, stamp: str) -> bool:
    """Whether ``product`` exists and ``record`` holds the ``stamp`` it was made with."""
    return product.is_file() and record.is_file() and record.read_text() == stamp


def collect_stage(out: Path, fmu_dir: Path, quick: bool = False, log=print) -> Dataset:  # noqa: ANN001
    """Collect the default (or quick) campaign into OUT/data, reusing the experiments up to date."""
    data_dir = out / "data"
    log(f"collect: {'quick' if quick else 'default'} campaign into {data_dir}")
    result = collect(data_dir, fmu_dir, default_design(quick=quick), progress=True)
    if result.failed:
        log(f"collect: {len(result.failed)} experiment(s) failed: " + "; ".join(n for n, _ in result.failed))
    if not (data_dir / INDEX).exists():
        raise RuntimeError(f"collect wrote no dataset index in {data_dir}")
    return result.dataset


def _identify_json(name: str) -> tuple[str, dict[str, str]]:
    """The spec of sensor ``name`` identified on the data its worker was forked with, and the best spec
    of each other structure type, as JSON."""
    (dataset,) = forked.data()
    kind = next(k for k in SENSORS if k.name == name)
    spec, others = identify_structures(kind, dataset, progress=False, workers=1)   # the sensors share the cores
    return spec.to_json(), {k: v.to_json() for k, v in others.items()}


def identify_stage(out: Path, dataset: Dataset, log=print, workers: int = forked.WORKERS) -> dict[str, Path]:  # noqa: ANN001
    """Identify every sensor of :data:`SENSORS` into OUT/specs, with the best spec of each other
    structure type in OUT/specs/<sensor>.structures (a sensor is reused while the dataset it was
    identified from is unchanged), in up to ``workers`` processes forked with the data
    (:mod:`.forked`; in the order of :data:`SENSORS`, the longest first; a failure cancels the
    sensors not started yet), with a progress bar over the sensors."""
    digest = _data_digest(out / "data")
    spec_dir = out / "specs"
    spec_dir.mkdir(parents=True, exist_ok=True)
    paths = {kind.name: spec_dir / f"{kind.name}.json" for kind in SENSORS}
    stamps = {kind.name: spec_dir / f"{kind.name}.data-digest" for kind in SENSORS}
    todo = []
    for kind in SENSORS:
        path = paths[kind.name]
        if _up_to_date(path, stamps[kind.name], digest) and alternatives.current(path):
            log(f"identify {kind.name}: reused {path}")
        else:
            todo.append(kind)

    def store(kind: SensorKind, text: str, others: dict[str, str]) -> None:
        stamp = stamps[kind.name]
        stamp.unlink(missing_ok=True)        # an interrupted store is identified again, not reused
        paths[kind.name].write_text(text)
        alternatives.write(paths[kind.name], others)
        stamp.write_text(digest)
        spec = ObserverSpec.from_json(text)
        log(f"identify {kind.name}: candidates by validation error\n"
            + candidate_table(spec).drop(columns=["error"]).to_string())
        log(f"identify {kind.name}: selected {spec.selection.get('selected')} -> {paths[kind.name]}; "
            f"the best of each other structure ({', '.join(sorted(others))}) in "
            f"{alternatives.structures_dir(paths[kind.name])}")

    pool = forked.pool(workers, len(todo), dataset)
    if pool is not None:
        with forked.running(pool):
            futures = {pool.submit(_identify_json, kind.name): kind for kind in todo}
            for f in tqdm(as_completed(futures), total=len(futures), desc="identify", unit="sensor"):
                store(futures[f], *f.result())
    else:
        for kind in todo:      # one sensor (or one worker): its candidates fitted side by side instead
            spec, others = identify_structures(kind, dataset, progress=False, workers=workers)
            store(kind, spec.to_json(), {k: v.to_json() for k, v in others.items()})
    return paths


def _code_digest() -> str:
    """A hash of the identify package's sources (what scores and baselines are computed with)."""
    h = hashlib.sha256()
    for p in sorted(Path(__file__).parent.rglob("*.py")):
        h.update(p.relative_to(Path(__file__).parent).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def evaluate_stage(out: Path, dataset: Dataset, specs: dict[str, Path], two_step: bool | Collection[str] = False,
                   log=print) -> dict[str, pd.DataFrame]:  # noqa: ANN001
    """Score each spec, the best spec of each other structure type beside it (:mod:`.alternatives`)
    and on request the two-step baselines (for every sensor, or for those named in ``two_step``) on the
    test split into OUT/identify/<sensor>; returns the comparison against the truth per sensor, the
    selected spec's row first. A sensor's scores are reused while its specs, the dataset, the request
    and the identify code are unchanged."""
    comps = {}
    data = _data_digest(out / "data")
    for name, path in specs.items():
        baselines = two_step if isinstance(two_step, bool) else name in two_step
        folder = out / "identify" / name
        others = alternatives.structure_specs(path)
        h = hashlib.sha256(path.read_bytes())
        for p in others:
            h.update(p.name.encode())
            h.update(p.read_bytes())
        stamp = h.hexdigest()[:16] + f"-{data}-{baselines}-{_code_digest()}"
        record, table_csv = folder / "scores.digest", folder / "comparison_truth.csv"
        if _up_to_date(table_csv, record, stamp):
            log(f"evaluate {name}: reused {table_csv}")
            comps[name] = pd.read_csv(table_csv)
            continue
        record.unlink(missing_ok=True)
        table, _ = evaluate_specs([path], dataset, folder, two_step=baselines, alternatives=others)
        comps[name] = comparison(table, "truth")
        record.write_text(stamp)
    return comps


def ceiling_stage(out: Path, fmu_dir: Path, quick: bool = False, log=print) -> pd.DataFrame:  # noqa: ANN001
    """The modal sensor's ceiling (:func:`.ceiling.modal_ceiling`) on the default (or quick) design's
    modal experiments into OUT/identify/modal_ceiling.csv, reused while the loop's FMUs, the design
    and the identify code are unchanged."""
    from .ceiling import modal_ceiling
    folder = out / "identify"
    folder.mkdir(parents=True, exist_ok=True)
    design = [e for e in default_design(quick=quick) if "modal" in e.sensors]
    stamp = "-".join([fmu_signature(fmu_dir), hashlib.sha256("".join(e.digest() for e in design).encode())
                      .hexdigest()[:16], _code_digest()])
    record, table_csv = folder / "modal_ceiling.digest", folder / "modal_ceiling.csv"
    if _up_to_date(table_csv, record, stamp):
        log(f"modal ceiling: reused {table_csv}")
        return pd.read_csv(table_csv)
    record.unlink(missing_ok=True)
    table = modal_ceiling(fmu_dir, design)
    table.to_csv(table_csv, index=False)
    record.write_text(stamp)
    return table


def dataset_line(dataset: Dataset) -> str:
    """One sentence: the experiments and seconds of each split of ``dataset``."""
    split = dataset.summary().groupby("split")["duration"].agg(["count", "sum"])
    return "Dataset: " + ", ".join(f"{s} {int(r['count'])} experiments ({r['sum']:.0f} s)"
                                   for s, r in split.iterrows()) + "."


def summary_lines(chain: ChainResult) -> list[str]:
    """Markdown: the identification result of each sensor on the test experiments."""
    lines = ["## Virtual sensors identified from the data (held-out test experiments, against the truth)", ""]
    lines.append(dataset_line(chain.dataset))
    for name, comp in chain.comparisons.items():
        lines += ["", f"### {name} ({chain.specs[name].name})", "", to_markdown(comp.round(4))]
    return lines


def summary_json(chain: ChainResult) -> dict:
    return {name: json.loads(comp.to_json(orient="records")) for name, comp in chain.comparisons.items()}
