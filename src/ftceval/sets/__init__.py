"""Set core: zonotopes, constrained zonotopes, interval matrices, order reduction, certified
LP tests.

Every over-approximation here contains the true set; every exact test returns a proven
answer or says ``unknown``. Nothing in this package knows about scenarios or models.
"""

from .constrained import ConstrainedZonotope
from .constrained_containment import (
    AffineCertificate,
    ConstrainedContainment,
    affine_certificate,
    polygon_containment,
)
from .constrained_lp import Emptiness, Support
from .constrained_polygon import Polygon, polygon
from .constrained_polytope import Polytope, polytope
from .constrained_reduction import ConstraintReduction, factor_bounds
from .containment import (
    NORM_TOL,
    RESIDUAL_TOL,
    SOLVER,
    ContainmentResult,
    InconclusiveTestError,
    PointMembership,
    contains,
    contains_point,
    intersection_membership,
    is_disjoint,
    point_membership,
    sadraddini_tedrake,
)
from .intersection import intersect, intersect_bounds, intersect_strip
from .interval_matrix import IntervalMatrix
from .reduction import reduce_order
from .zonotope import ReductionMethod, Zonotope

__all__ = [
    "NORM_TOL",
    "RESIDUAL_TOL",
    "SOLVER",
    "AffineCertificate",
    "ConstrainedContainment",
    "ConstrainedZonotope",
    "ConstraintReduction",
    "ContainmentResult",
    "Emptiness",
    "InconclusiveTestError",
    "IntervalMatrix",
    "PointMembership",
    "Polygon",
    "Polytope",
    "ReductionMethod",
    "Support",
    "Zonotope",
    "affine_certificate",
    "contains",
    "contains_point",
    "factor_bounds",
    "intersect",
    "intersect_bounds",
    "intersect_strip",
    "intersection_membership",
    "is_disjoint",
    "point_membership",
    "polygon",
    "polygon_containment",
    "polytope",
    "reduce_order",
    "sadraddini_tedrake",
]
