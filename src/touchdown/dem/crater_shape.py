"""The fresh simple crater: size-dependent depth, rim height and profile.

**Depth.** The rim-to-floor depth over the diameter of a *fresh* small lunar crater falls with
size: Stopar et al. (2017, Icarus 298, 34–48) sort the freshest craters they measured, down to
D = 40 m, into d/D ≈ 0.21 (D > 400 m), 0.17 (200–400 m), 0.15 (100–200 m) and 0.13
(40–100 m); below 40 m, where their survey stops, the table continues with 0.11 (10–40 m)
and 0.10 (< 10 m), the extrapolation NASA's synthterrain uses ("Stopar step"), in line with
the 0.10–0.13 below 40 m that issue 19's review cites from Stopar et al. (2017) and Sun et al.
(2018). :func:`fresh_depth_ratio` is that table,
capped so that no wall is steeper than the angle of repose (below).

**Rim.** Pike (1977) finds rim height ≈ 0.036 D and depth ≈ 0.196 D for fresh simple lunar
craters, so the rim stands at ``RIM_FRACTION`` = 0.036 / 0.196 ≈ 0.18 of the depth.

**Profile.** With s = r / R (R = D / 2), depth d·D and rim height h·D = ρ·d·D (ρ the rim
fraction), the height is D·d·u(s) with the unit profile
    s ≤ 1:      u = s² − 1 + ρ                               (parabolic bowl)
    1 < s ≤ 3:  u = ρ·(s^−3 − 3^−3) / (1 − 3^−3)              (ejecta blanket, zero at 3 R)
The wall is steepest at the rim, where dz/dr = 4·d: a wall at most θ needs d ≤ tan θ / 4,
which is 0.156 for the default θ = 32°, inside the 30–35° angle of repose of loose granular
regolith the review takes (a modelling choice, not a measurement; it binds only above
D = 100 m, where Stopar's d/D exceeds 0.156).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
#: Fresh rim height over fresh rim-to-floor depth (Pike 1977: 0.036 D / 0.196 D).
RIM_FRACTION = 0.036 / 0.196
#: The fresh profile is zero beyond this many radii (the end of the ejecta blanket).
EJECTA_REACH = 3.0
#: Stopar et al. (2017) fresh d/D by diameter class: (lower bound of D in metres, d/D),
#: largest first; the two classes below 40 m are the extrapolation (module docstring).
STOPAR_FRESH = ((400.0, 0.21), (200.0, 0.17), (100.0, 0.15), (40.0, 0.13), (10.0, 0.11))
STOPAR_SMALLEST = 0.10


def fresh_depth_ratio(diameter: Array, repose_deg: float) -> Array:
    """Fresh rim-to-floor d/D of craters of ``diameter`` metres (Stopar et al. 2017 classes),
    at most tan(repose) / 4 so the fresh wall is no steeper than the angle of repose.
    """
    d = np.asarray(diameter, dtype=np.float64)
    ratio = np.full(d.shape, STOPAR_SMALLEST)
    for bound, value in reversed(STOPAR_FRESH):
        ratio = np.where(d > bound, value, ratio)
    return np.minimum(ratio, math.tan(math.radians(repose_deg)) / 4.0)


def unit_profile(s: Array, rim_fraction: float = RIM_FRACTION) -> Array:
    """The fresh profile u(s) per unit depth (module docstring): −1 + ρ at the centre, ρ at
    the rim (s = 1), falling as s^−3 to 0 at 3 radii.
    """
    s = np.asarray(s, dtype=np.float64)
    tail = EJECTA_REACH**-3
    ejecta = rim_fraction * (np.maximum(s, 1.0) ** -3 - tail) / (1.0 - tail)
    out = np.where(s <= 1.0, s**2 - 1.0 + rim_fraction, ejecta)
    return np.where(s <= EJECTA_REACH, out, 0.0)
