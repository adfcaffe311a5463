"""Two-step baselines' cost: the extended Kalman filter's passes over the validation experiments
(what its noise tuning repeats about 40 times), run one experiment at a time and all together.

    python benchmarks/twostep.py --data DIR [--fits]

Prints the wall time of one pass of the perfect-model EKF (default noise, each experiment's parameters)
over the yaw-rate validation experiments run one at a time (the baseline, in this process) and run
together (:func:`vsensor.identify.twostep.ekf.run_many`), the ratio, and the largest difference
between the two. With ``--fits`` also the fit (noise tuning included) of each yaw-rate baseline,
as a multiple of the baseline pass. The baseline is the same batched code on one run at a time,
not the scalar per-sample loop it replaced (tests/test_identify_twostep.py keeps that loop as the
reference the batched filter must reproduce); per run it costs about 3 times that loop.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from threadpoolctl import threadpool_limits

from vsensor.identify.dataset import load_dataset
from vsensor.identify.report import two_step_estimators
from vsensor.identify.select import for_sensor
from vsensor.identify.signals import YAW_RATE
from vsensor.identify.twostep.yaw_filters import SingleTrackEKF, YawNoise


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", required=True, help="dataset folder (e.g. from `vsensor collect`)")
    p.add_argument("--fits", action="store_true", help="also time each yaw-rate baseline's fit")
    args = p.parse_args()
    data = for_sensor(load_dataset(args.data), YAW_RATE)
    val = list(data.split("validation"))
    if not val:
        raise SystemExit(f"{args.data}: no yaw-rate validation experiment")
    with threadpool_limits(1, "blas"):
        est = SingleTrackEKF("exact", noise=YawNoise(), tune=False).fit(data, YAW_RATE)
        t0 = time.perf_counter()
        alone = [est.predict(e) for e in val]
        t_alone = time.perf_counter() - t0
        t0 = time.perf_counter()
        together = est.predict_many(val)
        t_together = time.perf_counter() - t0
        diff = max(float(np.max(np.abs(a - b))) for a, b in zip(alone, together))
        samples = sum(len(e.data) for e in val)
        print(f"EKF pass over {len(val)} validation experiments ({samples} samples):")
        print(f"  one at a time (baseline) {t_alone:7.2f} s")
        print(f"  together                 {t_together:7.2f} s   ratio {t_together / t_alone:.3f}"
              f"   largest difference {diff:.1e} rad/s")
        if args.fits:
            for label, baseline in two_step_estimators(YAW_RATE).items():
                t0 = time.perf_counter()
                baseline.fit(data, YAW_RATE)  # type: ignore[attr-defined]
                dt = time.perf_counter() - t0
                print(f"  fit {label:32s} {dt:7.1f} s   {dt / t_alone:6.1f} x the baseline pass")


if __name__ == "__main__":
    main()
