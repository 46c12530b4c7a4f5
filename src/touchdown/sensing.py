"""Altitude-limited sensing (model §3, §10): one look by the sensor model ``Params.sensor``.

The belief, the schedule w(z), the designed update and the touchdown reveal live in
:mod:`touchdown.belief`, below the sensor models, and are re-exported here; what one look
does to the belief is the sensor model's (:mod:`touchdown.sensors`).
"""

from __future__ import annotations

from touchdown.belief import Belief, designed_update, schedule, sigma_after, touchdown
from touchdown.params import Params
from touchdown.sensors import sensor_for
from touchdown.terrain import Terrain

__all__ = ["Belief", "designed_update", "schedule", "sense", "sigma_after", "touchdown"]


def sense(belief: Belief, terrain: Terrain, cell: tuple[int, int], z: int, params: Params) -> None:
    """One look at ``cell`` and altitude ``z`` by the sensor model ``params.sensor`` (§3, §10).

    Updates ``belief`` in place over the footprint F(cell, z); cells outside it are unchanged.
    """
    sensor_for(params).sense(belief, terrain, cell, z)
