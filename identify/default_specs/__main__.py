"""Regenerate the shipped default specs: ``python -m vsensor.identify.default_specs --data DIR [--out FOLDER]``.

DIR is a dataset of the default campaign (``vsensor collect --out DIR``); when it holds no dataset
yet, the default campaign is collected into it first (the FMUs are built into a temporary folder).
The specs are identified exactly as ``vsensor identify`` does (the default candidates, selected on
the validation experiments) and written as ``<sensor>.json``, with their figures on the test
manoeuvres the staleness test uses as ``<sensor>.scores.csv``, into FOLDER: by default
``identify/default_specs`` of the source checkout in the current folder (the installed package's
copy is not the one to edit).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from ..collect import collect
from ..dataset import INDEX, load_dataset
from ..design import default_design
from ..select import identify
from . import SENSORS, score


def _out(arg: str | None) -> Path:
    if arg:
        return Path(arg)
    here = Path.cwd() / "identify" / "default_specs"
    if not (here / "__init__.py").is_file():
        raise SystemExit("--out FOLDER is needed outside a source checkout (no identify/default_specs here)")
    return here


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m vsensor.identify.default_specs", description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", required=True, help="dataset folder of the default campaign (collected there if empty)")
    ap.add_argument("--out", help="where to write the specs (default: identify/default_specs of the checkout here)")
    args = ap.parse_args(argv)
    out, data = _out(args.out), Path(args.data)
    if not (data / INDEX).is_file():
        from vsensor.cosim.build import build_all
        with tempfile.TemporaryDirectory(prefix="vsensor-fmus-") as fmus:
            build_all(fmus)
            print(f"collect: the default campaign into {data}")
            collect(data, Path(fmus), default_design(), progress=True)
    dataset = load_dataset(data)
    out.mkdir(parents=True, exist_ok=True)
    for kind in SENSORS:
        spec = identify(kind, dataset, progress=True)
        p = spec.save(out / f"{kind.name}.json")
        scores = score(spec, dataset)
        scores.to_csv(out / f"{kind.name}.scores.csv", index=False)
        print(f"{kind.name}: {spec.selection.get('selected')} -> {p}\n" + scores.round(3).to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
