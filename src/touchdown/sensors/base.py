"""The sensor-model protocol and its name → class registry (model §10).

A sensor model is the one place where a look at (i, j, z) changes the belief. It also
predicts the σ a cell would keep after one look at an altitude, which the exploratory gain of
§5 reads. A new sensor is one class plus one :func:`register_sensor` line; planners, MCTS and
the environment ask the sensor and never branch on its name.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from touchdown.belief import Belief
from touchdown.errors import TouchdownError
from touchdown.params import Params
from touchdown.sensor_names import add_sensor_name, remove_sensor_name
from touchdown.terrain import Terrain

Array = NDArray[np.float64]


class Sensor(Protocol):
    """A sensor model, built once per parameter set; the world it looks at is the terrain.

    A sensor may set ``silent_above_z_upd = True`` when a look at z ≥ z_upd on the initial
    belief provably changes nothing; runners then skip those looks.
    """

    def sense(self, belief: Belief, terrain: Terrain, cell: tuple[int, int], z: int) -> None:
        """One look at ``cell`` and altitude ``z``: update ``belief`` in place over F(cell, z)."""
        ...

    def predicted_sigma(self, sigma: Array, z: int) -> Array:
        """σ of each cell after one look at altitude ``z``, elementwise on ``sigma`` (§5)."""
        ...


SensorClass = Callable[[Params], Sensor]
SENSORS: dict[str, SensorClass] = {}


def register_sensor(name: str) -> Callable[[SensorClass], SensorClass]:
    """Register a sensor class (built as ``cls(params)``) under ``name`` (decorator)."""

    def decorate(cls: SensorClass) -> SensorClass:
        SENSORS[name] = cls
        add_sensor_name(name)
        sensor_for.cache_clear()
        return cls

    return decorate


def unregister_sensor(name: str) -> None:
    """Forget the sensor registered under ``name`` (its class and its name)."""
    SENSORS.pop(name, None)
    remove_sensor_name(name)
    sensor_for.cache_clear()


def sensor_names() -> list[str]:
    """Every registered sensor name."""
    return list(SENSORS)


@lru_cache(maxsize=64)
def sensor_for(params: Params) -> Sensor:
    """The sensor model ``params.sensor`` built for ``params`` (cached per parameter set)."""
    try:
        cls = SENSORS[params.sensor]
    except KeyError:
        raise TouchdownError(
            f"unknown sensor {params.sensor!r} (known: {', '.join(SENSORS)})"
        ) from None
    return cls(params)
