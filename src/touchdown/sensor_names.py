"""The names of the sensor models (model §10), known without importing their code.

:class:`touchdown.Params` checks ``sensor`` against these names, and the experiment files
check ``sensors``; the implementations (:mod:`touchdown.sensors`) sit above the parameters
and register their names here as they register their classes, so every import points down.
"""

from __future__ import annotations

from touchdown.errors import TouchdownError, did_you_mean

#: Every sensor name, in registration order: the built-ins first (their classes are in
#: :mod:`touchdown.sensors`), then each one ``touchdown.sensors.register_sensor`` adds.
SENSOR_NAMES: list[str] = ["designed", "gaussian"]


def add_sensor_name(name: str) -> None:
    """Record ``name`` as a sensor name (``register_sensor`` calls this)."""
    if name not in SENSOR_NAMES:
        SENSOR_NAMES.append(name)


def remove_sensor_name(name: str) -> None:
    """Forget a sensor name registered by a user (``unregister_sensor`` calls this)."""
    if name in SENSOR_NAMES:
        SENSOR_NAMES.remove(name)


def check_sensor_name(name: object, where: str = "") -> str:
    """``name`` if it is a sensor name, else one :class:`TouchdownError` line with a
    suggestion and the known names.
    """
    if not isinstance(name, str) or name not in SENSOR_NAMES:
        raise TouchdownError(
            f"{where}unknown sensor {name!r}{did_you_mean(str(name), SENSOR_NAMES)} "
            f"(known: {', '.join(SENSOR_NAMES)})"
        )
    return name
