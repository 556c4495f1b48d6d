"""ftceval: actuator fault-tolerance evaluation of MPC-controlled LPV plants.

The package implements the viability-theory approach of *Actuator fault tolerance evaluation
approach of nonlinear model predictive control systems using viability theory*: viability
kernels and capture basins computed on zonotopes decide, for each actuator fault, whether the
controller can still bring the state into the target within the allowed number of steps.

Layers (each imports only the ones before it): ``sets`` (and ``boxes``, the one box type)
-> ``model`` -> ``scenario`` -> ``viability`` -> ``report`` / ``replay`` / ``plot`` ->
``cli``.
"""

import os

# OpenBLAS threads cost more than they give on the small dense products of set operations:
# with the default (one thread per core) the n = 64 basin benchmark ran 17.8x slower on a
# 2-core machine, the time going to thread start-up in ``np.linalg.norm``. So one
# thread, unless the user chose otherwise. It must be set before numpy is first imported
# (OpenBLAS reads it when loaded): every ``ftceval`` module imports this package first.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"

__all__ = ["__version__"]
