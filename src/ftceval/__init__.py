"""ftceval: actuator fault-tolerance evaluation of MPC-controlled LPV plants.

The package implements the viability-theory approach of *Actuator fault tolerance evaluation
approach of nonlinear model predictive control systems using viability theory*: viability
kernels and capture basins computed on zonotopes decide, for each actuator fault, whether the
controller can still bring the state into the target within the allowed number of steps.

Layers (each imports only the ones before it): ``sets`` -> ``model`` -> ``scenario`` ->
``viability`` -> ``report`` / ``replay`` / ``plot`` -> ``cli``.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
