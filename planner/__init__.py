"""planner: exact parallel-jaw grips on a polygonal slice (Smith et al., "Computing
Parallel-Jaw Grips"), as pure functions over numpy arrays and shapely polygons.

>>> from shapely.geometry import box
>>> result = plan(box(0, 0, 40, 20), params=PlanParams(mu=0.3, epsilon=1.0))
>>> [round(g.width, 6) for g in result.grips]
[20.0, 40.0]
"""

from planner.errors import GripwatchError, InvalidGeometryError, InvalidParameterError
from planner.geojson import slice_from_geojson
from planner.params import PlanParams
from planner.plan import plan
from planner.result import SCHEMA_VERSION, ConeResult, Grip, PairResult, PlanResult
from planner.slice_model import SliceModel, build_slice_model

__all__ = [
    "plan",
    "PlanParams",
    "PlanResult",
    "PairResult",
    "Grip",
    "ConeResult",
    "SliceModel",
    "build_slice_model",
    "slice_from_geojson",
    "SCHEMA_VERSION",
    "GripwatchError",
    "InvalidGeometryError",
    "InvalidParameterError",
]
