"""Landing value from a hazard map: the mapping registry (pluggable like a score, model §4).

A mapping turns slope (degrees) and roughness (metres) arrays into landing values Y; it is a
pure vectorised function registered by name. The default ``linear`` mapping is
Y = clip(10 − 20·max(slope / slope_max, roughness / roughness_max), −10, 10): a flat smooth
pad scores 10, a pad at half of either limit 0, and one at the limit or beyond −10. Cells
without an assessment (no-data under the pad, NaN) are hazardous: Y = −10.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from touchdown.errors import TouchdownError

Array = NDArray[np.float64]
#: ``mapping(slope_deg, roughness_m, slope_max_deg, roughness_max_m) -> Y``.
ValueMapping = Callable[[Array, Array, float, float], Array]

VALUE_MAPPINGS: dict[str, ValueMapping] = {}
#: The value of a cell with no assessment (no-data pixels under the pad).
HAZARDOUS = -10.0


def register_value_mapping(name: str) -> Callable[[ValueMapping], ValueMapping]:
    """Register a hazard → value mapping under ``name`` (decorator)."""

    def decorate(fn: ValueMapping) -> ValueMapping:
        VALUE_MAPPINGS[name] = fn
        return fn

    return decorate


@register_value_mapping("linear")
def linear_value(
    slope_deg: Array, roughness_m: Array, slope_max_deg: float, roughness_max_m: float
) -> Array:
    """Y = clip(10 − 20·max(slope / slope_max, roughness / roughness_max), −10, 10)."""
    severity = np.maximum(slope_deg / slope_max_deg, roughness_m / roughness_max_m)
    return np.clip(10.0 - 20.0 * severity, -10.0, 10.0)


def landing_value(
    slope_deg: Array,
    roughness_m: Array,
    slope_max_deg: float = 10.0,
    roughness_max_m: float = 0.3,
    mapping: str = "linear",
) -> Array:
    """Y of every cell by the named mapping; NaN hazards (no data) give −10."""
    try:
        fn = VALUE_MAPPINGS[mapping]
    except KeyError:
        known = ", ".join(sorted(VALUE_MAPPINGS))
        raise TouchdownError(f"unknown value mapping {mapping!r} (known: {known})") from None
    missing = np.isnan(slope_deg) | np.isnan(roughness_m)
    with np.errstate(invalid="ignore"):
        y = np.asarray(fn(slope_deg, roughness_m, slope_max_deg, roughness_max_m), dtype=float)
    return np.where(missing, HAZARDOUS, y)
