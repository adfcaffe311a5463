"""Identification cost: both virtual sensors (yaw rate with and without ay, modal) identified from
the default campaign's data, collect excluded.

    python benchmarks/identify.py [--data DIR] [--fmus DIR]

Without --data the default campaign is collected first into benchmarks/.cache/data (reused on the
next run; not timed). Each identification fits the default search (every structure: linear, LPV,
recursive, state-space, NSM) as ``vsensor identify`` does, its candidates in two worker processes on
this 2-core machine (``identify(workers=2)``, the default). Prints the wall time of each
identification, the total against the 60 s
target (and the yaw-rate pair against its 40 s share, the modal spec against its 20 s), and each as a
ratio to a baseline measured in the same process: one plain least-squares solve (numpy lstsq, one BLAS
thread as identify runs) on the stacked lagged regressor (10 lags) of the same training data, i.e. what
a single linear fit costs. ``--sensors`` picks the specs (e.g. ``--sensors yaw-rate yaw-rate-no-ay``).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from vsensor.identify.dataset import load_dataset
from vsensor.identify.regressors import stack
from vsensor.identify.select import for_sensor, identify
from vsensor.identify.signals import MODAL, YAW_RATE, YAW_RATE_NO_AY

TARGET_S = 60.0
YAW_BUDGET_S = 40.0
"""Share of the target for the two yaw-rate specs (the modal one has the other 20 s)."""
MODAL_BUDGET_S = 20.0
SENSORS = (YAW_RATE, YAW_RATE_NO_AY, MODAL)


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
    p.add_argument("--sensors", nargs="+", choices=[k.name for k in SENSORS], default=[k.name for k in SENSORS],
                   help="the specs to identify (default: all three)")
    args = p.parse_args()
    dataset = load_dataset(_data(args))
    seconds: dict[str, float] = {}
    print(f"{'sensor':<16} {'identify [s]':>12} {'one lstsq [s]':>14} {'ratio':>8}  selected")
    for kind in SENSORS:
        if kind.name not in args.sensors:
            continue
        with threadpool_limits(1, "blas"):     # as identify runs its products
            base = _baseline(dataset, kind)
        t0 = time.perf_counter()
        spec = identify(kind, dataset, progress=False)
        dt = seconds[kind.name] = time.perf_counter() - t0
        print(f"{kind.name:<16} {dt:12.2f} {base:14.3f} {dt / base:8.1f}  {spec.selection.get('selected', '')}")
    for label, names, budget in (("yaw rate (with and without ay)", (YAW_RATE.name, YAW_RATE_NO_AY.name), YAW_BUDGET_S),
                                 ("modal", (MODAL.name,), MODAL_BUDGET_S), ("all three", tuple(k.name for k in SENSORS), TARGET_S)):
        if all(n in seconds for n in names):
            total = sum(seconds[n] for n in names)
            print(f"{label}: {total:.1f} s (budget <= {budget:.0f} s): {total / budget:.2f} of the budget")


if __name__ == "__main__":
    main()
