"""Identification cost: both virtual sensors (yaw rate with and without ay, modal) identified from
the default campaign's data, collect excluded.

    python benchmarks/identify.py [--data DIR] [--fmus DIR]

Without --data the default campaign is collected first into benchmarks/.cache/data (reused on the
next run; not timed). Prints the wall time of each identification, the total against the 60 s
target, and each as a ratio to a baseline measured in the same process: one plain least-squares
solve (numpy lstsq) on the stacked lagged regressor (10 lags) of the same training data, i.e. what a
single linear fit costs.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from vsensor.identify.dataset import load_dataset
from vsensor.identify.regressors import stack
from vsensor.identify.select import for_sensor, identify
from vsensor.identify.signals import MODAL, YAW_RATE, YAW_RATE_NO_AY

TARGET_S = 60.0


def _data(args: argparse.Namespace) -> Path:
    if args.data:
        return Path(args.data)
    from vsensor.cosim.build import build_all
    from vsensor.identify.collect import collect
    out = Path(__file__).parent / ".cache" / "data"
    with tempfile.TemporaryDirectory() as tmp:
        fmus = Path(args.fmus) if args.fmus else Path(tmp)
        if not args.fmus:
            build_all(fmus)
        collect(out, fmus, progress=True)
    return out


def _baseline(dataset, kind) -> float:
    train = for_sensor(dataset, kind).split("train")
    t0 = time.perf_counter()
    w, z = stack(train, kind, 10, 10)
    np.linalg.lstsq(np.hstack([w, np.ones((len(w), 1))]), z, rcond=None)
    return time.perf_counter() - t0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", help="dataset folder (default: collect the default campaign into benchmarks/.cache)")
    p.add_argument("--fmus", help="built FMUs for the collect (default: build them)")
    args = p.parse_args()
    dataset = load_dataset(_data(args))
    total = 0.0
    print(f"{'sensor':<16} {'identify [s]':>12} {'one lstsq [s]':>14} {'ratio':>8}  selected")
    for kind in (YAW_RATE, YAW_RATE_NO_AY, MODAL):
        base = _baseline(dataset, kind)
        t0 = time.perf_counter()
        spec = identify(kind, dataset, progress=False)
        dt = time.perf_counter() - t0
        total += dt
        print(f"{kind.name:<16} {dt:12.2f} {base:14.3f} {dt / base:8.1f}  {spec.selection.get('selected', '')}")
    print(f"total {total:.1f} s for the three specs (target <= {TARGET_S:.0f} s): {total / TARGET_S:.2f} of the target")


if __name__ == "__main__":
    main()
