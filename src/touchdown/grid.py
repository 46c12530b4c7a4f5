"""Grid geometry and motion (SPEC §1, §3 footprint, §5 reachable set and step-toward).

Everything here is a function of the grid shape only. Per-position arrays (L1 distances,
step-toward tables) are computed by broadcasting once and cached, so a planner's decision is
a handful of whole-array operations.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

#: Action names in the fixed order of SPEC §1 (also the tie-break order).
ACTIONS: tuple[str, ...] = ("up", "down", "left", "right", "none")
UP, DOWN, LEFT, RIGHT, NONE = range(5)
#: Row and column displacement of each action, in ACTIONS order.
ACTION_DI = np.array([-1, 1, 0, 0, 0], dtype=np.int64)
ACTION_DJ = np.array([0, 0, -1, 1, 0], dtype=np.int64)

#: Tolerance of the footprint comparison ``dist <= r + 1e-9`` (SPEC §3).
FOOTPRINT_EPS = 1e-9


def action_index(name: str) -> int:
    """Index of an action name in SPEC order."""
    return ACTIONS.index(name)


def is_lateral(action: int) -> bool:
    """Whether an action is one of the four lateral moves (each costs c_move, even saturated)."""
    return action != NONE


def move(cell: tuple[int, int], action: int, shape: tuple[int, int]) -> tuple[int, int]:
    """Motion model T: one cell in the action's direction, saturated at the grid edge (§1)."""
    i = min(max(cell[0] + int(ACTION_DI[action]), 0), shape[0] - 1)
    j = min(max(cell[1] + int(ACTION_DJ[action]), 0), shape[1] - 1)
    return (i, j)


def footprint_radius(z: float, theta: float) -> float:
    """Footprint radius r(z) = z·tan(θ) in cells (§3)."""
    return z * math.tan(theta)


def footprint_window(
    cell: tuple[int, int], z: float, theta: float, shape: tuple[int, int]
) -> tuple[slice, slice, NDArray[np.bool_]]:
    """The footprint F(cell, z) as a bounding window and a mask inside it (§3).

    Returns ``(rows, cols, mask)`` such that ``array[rows, cols][mask]`` are exactly the cells
    whose Euclidean distance from ``cell`` is at most r(z) (compared as ``dist <= r + 1e-9``).
    """
    r = footprint_radius(z, theta) + FOOTPRINT_EPS
    reach = int(math.floor(r))
    i, j = cell
    i0, i1 = max(i - reach, 0), min(i + reach, shape[0] - 1)
    j0, j1 = max(j - reach, 0), min(j + reach, shape[1] - 1)
    di = np.arange(i0 - i, i1 - i + 1, dtype=np.float64)
    dj = np.arange(j0 - j, j1 - j + 1, dtype=np.float64)
    dist = np.sqrt(di[:, None] ** 2 + dj[None, :] ** 2)
    return slice(i0, i1 + 1), slice(j0, j1 + 1), dist <= r


def footprint_mask(
    cell: tuple[int, int], z: float, theta: float, shape: tuple[int, int]
) -> NDArray[np.bool_]:
    """The footprint F(cell, z) as a full-grid boolean mask (§3)."""
    rows, cols, inside = footprint_window(cell, z, theta, shape)
    mask = np.zeros(shape, dtype=bool)
    mask[rows, cols] = inside
    return mask


@lru_cache(maxsize=8192)
def l1_distance(cell: tuple[int, int], shape: tuple[int, int]) -> NDArray[np.float64]:
    """d(c) = |c_i − i| + |c_j − j| for every cell c, as float64 (§5). Cached, read-only."""
    di = np.abs(np.arange(shape[0], dtype=np.float64) - cell[0])
    dj = np.abs(np.arange(shape[1], dtype=np.float64) - cell[1])
    out = di[:, None] + dj[None, :]
    out.setflags(write=False)
    return out


def reachable_mask(cell: tuple[int, int], z: int, shape: tuple[int, int]) -> NDArray[np.bool_]:
    """R_t: cells with L1 distance from ``cell`` at most ``z`` (§5)."""
    return l1_distance(cell, shape) <= z


@lru_cache(maxsize=8192)
def step_toward_table(cell: tuple[int, int], shape: tuple[int, int]) -> NDArray[np.int8]:
    """a(c) for every target c: the action whose next cell is nearest to c (§5). Cached.

    Nearest is by squared Euclidean distance; the first action in SPEC order wins a tie
    (``argmin`` returns the first minimum). Saturated moves are included as they are.
    """
    ii = np.arange(shape[0], dtype=np.int64)
    jj = np.arange(shape[1], dtype=np.int64)
    d2 = np.empty((len(ACTIONS), shape[0], shape[1]), dtype=np.int64)
    for a in range(len(ACTIONS)):
        ni, nj = move(cell, a, shape)
        d2[a] = (ii[:, None] - ni) ** 2 + (jj[None, :] - nj) ** 2
    out = np.argmin(d2, axis=0).astype(np.int8)
    out.setflags(write=False)
    return out


def step_toward(cell: tuple[int, int], target: tuple[int, int], shape: tuple[int, int]) -> int:
    """The one-step action toward ``target`` (§5), in SPEC tie-break order."""
    return int(step_toward_table(cell, shape)[target])


def unravel(flat: int, shape: tuple[int, int]) -> tuple[int, int]:
    """Row-major flat index to (i, j)."""
    return (flat // shape[1], flat % shape[1])
