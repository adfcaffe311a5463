"""vsensor: virtual sensors identified directly from data, shipped as FMI 2.0 FMUs."""

import os

# The numerical hot paths work on small matrices (filter gains, Riccati equations, regressors of a
# few hundred columns) where a multi-threaded BLAS only adds synchronisation; vsensor runs in
# parallel by processes (test workers, campaign workers). One BLAS thread per process unless the
# user says otherwise (set before numpy is first imported through vsensor).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

__version__ = "0.1.0"
