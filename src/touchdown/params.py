"""Problem parameters: one frozen dataclass holding the defaults of model §1–§5."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

from touchdown.errors import TouchdownError
from touchdown.sensor_names import check_sensor_name

#: λ_explore chosen by the model §8 tuning protocol: the highest CE averaged over the four
#: exploratory policies and the regimes (k, σ_noise) ∈ {4, 15} × {2, 5}, on 500 tuning grids
#: of base seed 1 (evaluation uses seed 0). The sweep is the "Tuning of λ_explore" section of
#: ``docs/results/REPORT.md`` (study ``lambda-sweep`` of the ``paper`` preset).
TUNED_LAMBDA_EXPLORE = 0.03


_INT_FIELDS = ("rows", "cols", "z0", "z_upd")
_FLOAT_FIELDS = (
    "c_move",
    "sigma_noise",
    "theta",
    "k",
    "beta",
    "alpha",
    "lambda_travel",
    "lambda_explore",
    "prior_smoothing",
    "prior_min",
    "prior_max",
)


@dataclass(frozen=True)
class Params:
    """Every number of the descent, sensing and scoring model (model §1–§5).

    Attributes:
        rows: Grid rows n_r (cells).
        cols: Grid columns n_c (cells).
        z0: Starting altitude, which is also the number of decisions per episode.
        start: Starting cell (i, j), 0-based; ``None`` means ``(rows // 2, cols // 2)``.
        c_move: Cost of each lateral action (value units per action), §1.
        sigma_noise: Initial ambiguity σ₀ of every cell and scale of the default
            refinement (value units), §3.
        theta: Sensor cone half-angle (radians), §3.
        z_upd: Altitude below which sensing becomes informative (levels), §3.
        k: Sharpness of the information-release schedule; 0 is linear, §3.
        beta: Risk aversion β of the entropic scores and of the CE metric, §4/§7.
        alpha: CVaR / EVaR level α in (0, 1), §4.
        lambda_travel: Travel weight λ_travel per cell of L1 distance; ``None`` means c_move, §5.
        lambda_explore: Exploration-bonus weight λ_explore, §5 (tuned, §8).
        prior_smoothing: Std of the Gaussian filter of the default prior (cells), §2.
        prior_min: Minimum of the rescaled default prior, §2.
        prior_max: Maximum of the rescaled default prior, §2.
        sensor: Sensor model of a look, a name of :data:`touchdown.sensor_names.SENSOR_NAMES`, §10.

    """

    rows: int = 30
    cols: int = 30
    z0: int = 30
    start: tuple[int, int] | None = None
    c_move: float = 0.01
    sigma_noise: float = 5.0
    theta: float = math.pi / 8
    z_upd: int = 20
    k: float = 15.0
    beta: float = 0.5
    alpha: float = 0.8
    lambda_travel: float | None = None
    lambda_explore: float = TUNED_LAMBDA_EXPLORE
    prior_smoothing: float = 4.0
    prior_min: float = -10.0
    prior_max: float = 10.0
    sensor: str = "designed"

    def __post_init__(self) -> None:
        for name in _INT_FIELDS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise TouchdownError(f"{name} must be an integer, got {value!r}")
            object.__setattr__(self, name, int(value))
        for name in _FLOAT_FIELDS:
            value = getattr(self, name)
            if value is None and name == "lambda_travel":
                continue
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise TouchdownError(f"{name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise TouchdownError(f"{name} must be finite, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.start is not None:
            start = tuple(self.start)
            if len(start) != 2 or not all(
                isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in start
            ):
                raise TouchdownError(f"start must be two integers, got {self.start!r}")
            object.__setattr__(self, "start", (int(start[0]), int(start[1])))
        self.validate()

    def validate(self) -> None:
        """Refuse values outside their meaningful range with one line naming the field."""
        checks: list[tuple[bool, str]] = [
            (self.rows >= 1, f"rows must be >= 1, got {self.rows}"),
            (self.cols >= 1, f"cols must be >= 1, got {self.cols}"),
            (self.z0 >= 1, f"z0 must be >= 1, got {self.z0}"),
            (self.c_move >= 0, f"c_move must be >= 0, got {self.c_move}"),
            (self.sigma_noise >= 0, f"sigma_noise must be >= 0, got {self.sigma_noise}"),
            (0 <= self.theta < math.pi / 2, f"theta must be in [0, pi/2), got {self.theta}"),
            (self.z_upd >= 1, f"z_upd must be >= 1, got {self.z_upd}"),
            (self.k >= 0, f"k must be >= 0, got {self.k}"),
            (self.beta > 0, f"beta must be > 0, got {self.beta}"),
            (0 < self.alpha < 1, f"alpha must be in (0, 1), got {self.alpha}"),
            (self.lambda_explore >= 0, f"lambda_explore must be >= 0, got {self.lambda_explore}"),
            (
                self.prior_smoothing >= 0,
                f"prior_smoothing must be >= 0, got {self.prior_smoothing}",
            ),
            (self.prior_min < self.prior_max, "prior_min must be < prior_max"),
        ]
        if self.lambda_travel is not None:
            checks.append(
                (self.lambda_travel >= 0, f"lambda_travel must be >= 0, got {self.lambda_travel}")
            )
        for ok, message in checks:
            if not ok:
                raise TouchdownError(message)
        check_sensor_name(self.sensor)
        i, j = self.start_cell
        if not (0 <= i < self.rows and 0 <= j < self.cols):
            raise TouchdownError(f"start ({i}, {j}) is outside the {self.rows}x{self.cols} grid")

    @property
    def start_cell(self) -> tuple[int, int]:
        """The starting cell, (rows // 2, cols // 2) unless ``start`` is given (§1)."""
        if self.start is None:
            return (self.rows // 2, self.cols // 2)
        return self.start

    @property
    def travel_weight(self) -> float:
        """λ_travel, which defaults to c_move (§5)."""
        return self.c_move if self.lambda_travel is None else self.lambda_travel

    @property
    def shape(self) -> tuple[int, int]:
        """Grid shape (rows, cols)."""
        return (self.rows, self.cols)

    def with_(self, **changes: Any) -> Params:
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of every field, for JSON and experiment records."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any]) -> Params:
        """The problem of a :meth:`to_dict` record read back from JSON (``start`` a list or
        null there); fields not in ``raw`` take their defaults, an unknown one is refused.
        """
        values = dict(raw)
        if values.get("start") is not None:
            values["start"] = tuple(values["start"])
        return cls(**values)
