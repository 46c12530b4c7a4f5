"""Sensor models (model §10): the protocol, the registry and the built-in sensors.

``designed`` is the paper's update (§3); ``gaussian`` the noisy measurement with the exact
Bayesian belief. ``Params.sensor`` names the one an episode uses.
"""

from touchdown.sensors import designed, gaussian  # noqa: F401  (registers the built-ins)
from touchdown.sensors.base import (
    SENSORS,
    Sensor,
    register_sensor,
    sensor_for,
    sensor_names,
    unregister_sensor,
)
from touchdown.sensors.designed import DesignedSensor
from touchdown.sensors.gaussian import GaussianSensor, measurement_variance

__all__ = [
    "SENSORS",
    "DesignedSensor",
    "GaussianSensor",
    "Sensor",
    "measurement_variance",
    "register_sensor",
    "sensor_for",
    "sensor_names",
    "unregister_sensor",
]
