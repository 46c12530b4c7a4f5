"""Grid geometry and motion (model §1, §3 footprint, §5 reachable set and step-toward).

Everything here is a function of the grid shape only. Per-position arrays (L1 distances,
step-toward tables) are computed by broadcasting once and cached, so a planner's decision is
a handful of whole-array operations.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

#: Action names in the fixed order of model §1 (also the tie-break order).
ACTIONS: tuple[str, ...] = ("up", "down", "left", "right", "none")
UP, DOWN, LEFT, RIGHT, NONE = range(5)
#: Row and column displacement of each action, in ACTIONS order.
ACTION_DI = np.array([-1, 1, 0, 0, 0], dtype=np.int64)
ACTION_DJ = np.array([0, 0, -1, 1, 0], dtype=np.int64)

#: Tolerance of the footprint comparison ``dist <= r + 1e-9`` (model §3).
FOOTPRINT_EPS = 1e-9


def is_lateral(action: int) -> bool:
    """Whether an action is one of the four lateral moves (each costs c_move, even saturated)."""
    return action != NONE


_DI = tuple(int(d) for d in ACTION_DI)
_DJ = tuple(int(d) for d in ACTION_DJ)


def move(cell: tuple[int, int], action: int, shape: tuple[int, int]) -> tuple[int, int]:
    """Motion model T: one cell in the action's direction, saturated at the grid edge (§1)."""
    i = min(max(cell[0] + _DI[action], 0), shape[0] - 1)
    j = min(max(cell[1] + _DJ[action], 0), shape[1] - 1)
    return (i, j)


def footprint_radius(z: float, theta: float) -> float:
    """Footprint radius r(z) = z·tan(θ) in cells (§3)."""
    return z * math.tan(theta)


@lru_cache(maxsize=4096)
def footprint_disk(
    z: float, theta: float, cap: int
) -> tuple[int, NDArray[np.bool_], NDArray[np.float64]]:
    """Half-width R and the ``[2R+1, 2R+1]`` mask (bool and 0/1 float) of offsets within
    r(z) of the centre (§3), R at most ``cap`` (offsets beyond the grid never matter).
    """
    r = footprint_radius(z, theta) + FOOTPRINT_EPS
    half = min(int(math.floor(r)), cap)
    offsets = np.arange(-half, half + 1, dtype=np.float64)
    disk = np.sqrt(offsets[:, None] ** 2 + offsets[None, :] ** 2) <= r
    weights = disk.astype(np.float64)
    disk.setflags(write=False)
    weights.setflags(write=False)
    return half, disk, weights


def footprint_offsets(
    z_max: int, theta: float, cap: int
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Footprint offsets (di, dj) of F(·, z) for z = 0, …, z_max, row-major per altitude (§3).

    Returns ``(ptr, di, dj)``: altitude z's offsets are ``di[ptr[z]:ptr[z + 1]]``. Read off
    :func:`footprint_disk`, so the rule is the one of the native sensing;
    offsets are at most ``cap`` (beyond the grid from every cell).
    """
    ptr = [0]
    all_di: list[NDArray[np.int64]] = []
    all_dj: list[NDArray[np.int64]] = []
    for z in range(z_max + 1):
        half, disk, _ = footprint_disk(z, theta, cap)
        ii, jj = np.nonzero(disk)
        all_di.append((ii - half).astype(np.int64))
        all_dj.append((jj - half).astype(np.int64))
        ptr.append(ptr[-1] + len(ii))
    return np.asarray(ptr, dtype=np.int64), np.concatenate(all_di), np.concatenate(all_dj)


def footprint_window(
    cell: tuple[int, int], z: float, theta: float, shape: tuple[int, int]
) -> tuple[slice, slice, NDArray[np.bool_]]:
    """The footprint F(cell, z) as a bounding window and a mask inside it (§3).

    Returns ``(rows, cols, mask)`` such that ``array[rows, cols][mask]`` are exactly the cells
    whose Euclidean distance from ``cell`` is at most r(z) (compared as ``dist <= r + 1e-9``).
    """
    half, disk, _ = footprint_disk(z, theta, max(shape) - 1)
    i, j = cell
    i0, i1 = max(i - half, 0), min(i + half + 1, shape[0])
    j0, j1 = max(j - half, 0), min(j + half + 1, shape[1])
    mask = disk[i0 - i + half : i1 - i + half, j0 - j + half : j1 - j + half]
    return slice(i0, i1), slice(j0, j1), mask


def footprint_sum(
    values: NDArray[np.float64], cell: tuple[int, int], z: float, theta: float
) -> float:
    """Σ of ``values`` over the footprint F(cell, z) (§3).

    The cells are summed in row-major order by numpy's pairwise summation of a contiguous
    vector (``ndarray.sum``), an order the compiled engine reproduces exactly.
    """
    rows, cols, mask = footprint_window(cell, z, theta, (values.shape[0], values.shape[1]))
    return float(values[rows, cols][mask].sum())


def footprint_mask(
    cell: tuple[int, int], z: float, theta: float, shape: tuple[int, int]
) -> NDArray[np.bool_]:
    """The footprint F(cell, z) as a full-grid boolean mask (§3)."""
    rows, cols, inside = footprint_window(cell, z, theta, shape)
    mask = np.zeros(shape, dtype=bool)
    mask[rows, cols] = inside
    return mask


@lru_cache(maxsize=2048)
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


@lru_cache(maxsize=2048)
def step_toward_table(cell: tuple[int, int], shape: tuple[int, int]) -> NDArray[np.int8]:
    """a(c) for every target c: the action whose next cell is nearest to c (§5). Cached.

    Nearest is by squared Euclidean distance. Ties: ``none`` wins every tie it is part of
    (so on its target the lander holds instead of paying c_move for a saturated move into
    the edge); other ties go to the first action in the action order of §1 (``argmin``
    returns the first minimum). Saturated moves are included as they are.
    """
    ii = np.arange(shape[0], dtype=np.int64)
    jj = np.arange(shape[1], dtype=np.int64)
    d2 = np.empty((len(ACTIONS), shape[0], shape[1]), dtype=np.int64)
    for a in range(len(ACTIONS)):
        ni, nj = move(cell, a, shape)
        d2[a] = (ii[:, None] - ni) ** 2 + (jj[None, :] - nj) ** 2
    out = np.argmin(d2, axis=0).astype(np.int8)
    out[d2[NONE] == d2.min(axis=0)] = NONE
    out.setflags(write=False)
    return out


def step_toward_window(cell: tuple[int, int], rows: slice, cols: slice) -> NDArray[np.int8]:
    """a(c) for every target c in the window ``[rows, cols]`` (§5), by its closed form.

    On the target ``none`` (a saturated move only ties it, and ``none`` wins such ties); off
    it, the move along the axis of the larger offset, up/down first on a tie (that move is
    never saturated and strictly beats every other action). Equal to
    :func:`step_toward_table` on the window, at the cost of the window.
    """
    di = np.arange(rows.start, rows.stop, dtype=np.int64)[:, None] - cell[0]
    dj = np.arange(cols.start, cols.stop, dtype=np.int64)[None, :] - cell[1]
    vertical = np.where(di < 0, UP, DOWN)
    lateral = np.where(dj < 0, LEFT, RIGHT)
    out = np.where(np.abs(di) >= np.abs(dj), vertical, lateral).astype(np.int8)
    out[(di == 0) & (dj == 0)] = NONE
    return out


def step_toward(cell: tuple[int, int], target: tuple[int, int], shape: tuple[int, int]) -> int:
    """The one-step action toward ``target`` (§5): ``none`` on the target, else the move along
    the axis of the larger offset (up/down first on a tie); equal to :func:`step_toward_table`.
    """
    di = target[0] - cell[0]
    dj = target[1] - cell[1]
    if di == 0 and dj == 0:
        return NONE
    if abs(di) >= abs(dj):
        return UP if di < 0 else DOWN
    return LEFT if dj < 0 else RIGHT


def reachable_window(cell: tuple[int, int], z: int, shape: tuple[int, int]) -> tuple[slice, slice]:
    """The bounding window of R_t (the L1 diamond of radius ``z`` about ``cell``, §5)."""
    i, j = cell
    return (
        slice(max(i - z, 0), min(i + z + 1, shape[0])),
        slice(max(j - z, 0), min(j + z + 1, shape[1])),
    )


def l1_window(cell: tuple[int, int], rows: slice, cols: slice) -> NDArray[np.float64]:
    """d(c) = |c_i − i| + |c_j − j| over the window ``[rows, cols]``, as float64 (§5)."""
    di = np.abs(np.arange(rows.start, rows.stop, dtype=np.float64) - cell[0])
    dj = np.abs(np.arange(cols.start, cols.stop, dtype=np.float64) - cell[1])
    return di[:, None] + dj[None, :]


def unravel(flat: int, shape: tuple[int, int]) -> tuple[int, int]:
    """Row-major flat index to (i, j)."""
    return (flat // shape[1], flat % shape[1])
