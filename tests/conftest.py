"""Shared helpers: plain-loop reference implementations of model §1, §3 and §5.

They are written from SPEC alone, one cell at a time, so that the vectorised code in the
package is checked against something independent of it.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

SPEC_ACTIONS = ("up", "down", "left", "right", "none")
#: The score names of model §4's table.
SPEC_SCORES = (
    "mean",
    "entropic-cell",
    "entropic-max",
    "entropic-mean",
    "entropic-min",
    "cvar",
    "evar",
)
SPEC_DELTAS = ((-1, 0), (1, 0), (0, -1), (0, 1), (0, 0))


def brute_move(cell, action, shape):
    """T(s, a) of model §1: one cell in the action's direction, saturated at the edge."""
    di, dj = SPEC_DELTAS[action]
    i = min(max(cell[0] + di, 0), shape[0] - 1)
    j = min(max(cell[1] + dj, 0), shape[1] - 1)
    return (i, j)


def brute_step_toward(cell, target, shape):
    """model §5: the action with the smallest squared distance; `none` wins every tie it is
    part of, other ties go to the first action in the action order of §1.
    """
    d2 = []
    for a in range(5):
        ni, nj = brute_move(cell, a, shape)
        d2.append((ni - target[0]) ** 2 + (nj - target[1]) ** 2)
    if d2[4] == min(d2):
        return 4
    return d2.index(min(d2))


def brute_schedule(z, z_upd, k):
    """w(z) of model §3, written out."""
    if z > z_upd:
        return 0.0
    if k == 0:
        return 1.0 - z / z_upd
    return (math.exp(-k * z / z_upd) - math.exp(-k)) / (1.0 - math.exp(-k))


def brute_footprint(cell, z, theta, shape):
    """F(cell, z) of model §3 as a mask: Euclidean distance <= z·tan(θ) + 1e-9."""
    r = z * math.tan(theta)
    mask = np.zeros(shape, dtype=bool)
    for i in range(shape[0]):
        for j in range(shape[1]):
            if math.hypot(i - cell[0], j - cell[1]) <= r + 1e-9:
                mask[i, j] = True
    return mask


def brute_l1(cell, c):
    return abs(c[0] - cell[0]) + abs(c[1] - cell[1])


@pytest.fixture
def brute():
    """The plain-loop reference implementations, as one namespace."""
    return SimpleNamespace(
        move=brute_move,
        step_toward=brute_step_toward,
        schedule=brute_schedule,
        footprint=brute_footprint,
        l1=brute_l1,
    )


@pytest.fixture
def lawless_sensor():
    """A registered sensor that changes nothing and declares no predictive law of its look
    (model §12): its name, unregistered again afterwards.
    """
    from touchdown.sensors import register_sensor, unregister_sensor

    @register_sensor("lawless-test")
    class Lawless:
        def __init__(self, params):
            self.params = params

        def sense(self, belief, terrain, cell, z):
            pass

        def predicted_sigma(self, sigma, z):
            return sigma

    yield "lawless-test"
    unregister_sensor("lawless-test")
