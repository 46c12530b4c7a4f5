"""Crater degradation by topographic diffusion, and the degradation state of a population.

**Diffusion.** Small lunar craters degrade as if their topography diffused,
∂z/∂t = κ∇²z (Soderblom 1970; Fassett & Thomson 2014, JGR Planets 119, 2255–2271, who fit
κ to the maria's crater profiles). A radially symmetric crater of diameter D, written in
s = r / R (R = D / 2) and the dimensionless degradation state τ = κt / D², obeys
    ∂z/∂τ = 4·(1/s)·∂/∂s (s·∂z/∂s),
so its shape depends on τ alone: a crater that started as D·d·u(s) (the fresh profile of
:mod:`touchdown.dem.crater_shape`) is D·d·U(s, τ). :func:`diffusion_table` solves that
equation once, by Crank–Nicolson finite volumes on s ∈ [0, 16] (step 0.01, z = 0 at s = 16,
backward-Euler start), for τ on a grid uniform in √τ up to ``TAU_MAX``; a test holds it equal
to the 2-D heat kernel applied by FFT. Diffusion conserves volume, rounds the rim, widens the
crater and never steepens a wall (each slope component obeys the same equation), so a
degraded wall is no steeper than the fresh one.

**Population state.** Equilibrium (Trask 1966; the ``lunar`` generator's crater density is a
fraction of it) means craters of a size form as fast as they are erased. With a constant
production rate, craters that are counted until their depth falls to ``visible`` of its fresh
value have ages uniform on [0, lifetime], so τ is uniform on [0, τ_life] with τ_life the state
at which the depth is ``visible`` of fresh (:func:`lifetime`). κ drops out: the density is
given by the observed equilibrium size-frequency distribution, and only the state matters.
With the default ``visible`` = 0.2 (d/D ≈ 0.02 for 2–40 m craters), τ_life ≈ 0.06; 9 % of
craters are fresh, half have lost more than 60 % of their depth.

**Classes.** A crater is *fresh* (class 0) while its depth is ≥ 0.8 of fresh, *degraded*
(class 1) down to 0.4 and *heavily degraded* (class 2) below: three classes of this module's
own, by remaining depth.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import solve_banded

from touchdown.dem.crater_shape import RIM_FRACTION, unit_profile

Array = NDArray[np.float64]
#: A degraded crater is stamped out to this many radii (the fresh one ends at 3); the table
#: is tapered to zero between ``TAPER_FROM`` and here so the cut leaves no step.
CRATER_REACH = 3.5
TAPER_FROM = 3.0
#: The largest degradation state tabulated (depth ≈ 0.08 of fresh there).
TAU_MAX = 0.15
#: Depth (as a fraction of fresh) at the boundaries fresh | degraded | heavily degraded.
CLASS_BOUNDS = (0.8, 0.4)
_DS = 0.01
_S_DOMAIN = 16.0
_TAU_POINTS = 257


def _laplacian_bands(s: Array) -> tuple[Array, Array, Array]:
    """Lower, main and upper diagonals of 4·(1/s)·d/ds(s·d/ds) by finite volumes, with the
    origin's 2-D Laplacian 4·4(z₁ − z₀)/ds² and a zero last row (Dirichlet).
    """
    n = len(s)
    lower, main, upper = np.zeros(n), np.zeros(n), np.zeros(n)
    main[0], upper[0] = -4.0 / _DS**2, 4.0 / _DS**2
    i = np.arange(1, n - 1)
    out, inn = s[i] + _DS / 2, s[i] - _DS / 2
    lower[i] = inn / (s[i] * _DS**2)
    upper[i] = out / (s[i] * _DS**2)
    main[i] = -(out + inn) / (s[i] * _DS**2)
    return 4.0 * lower, 4.0 * main, 4.0 * upper


def _step(z: Array, dt: float, theta: float, bands: tuple[Array, Array, Array]) -> Array:
    """One θ-scheme step of dz/dτ = L z (θ = ½ Crank–Nicolson, 1 backward Euler)."""
    lower, main, upper = bands
    lz = main * z
    lz[:-1] += upper[:-1] * z[1:]
    lz[1:] += lower[1:] * z[:-1]
    rhs = z + (1.0 - theta) * dt * lz
    ab = np.zeros((3, len(z)))
    ab[0, 1:] = -theta * dt * upper[:-1]
    ab[1] = 1.0 - theta * dt * main
    ab[2, :-1] = -theta * dt * lower[1:]
    ab[1, -1], ab[2, -2], rhs[-1] = 1.0, 0.0, 0.0
    return solve_banded((1, 1), ab, rhs)


@lru_cache(maxsize=4)
def diffusion_table(rim_fraction: float = RIM_FRACTION) -> tuple[Array, Array, Array, Array]:
    """The degraded unit profiles (module docstring).

    Returns:
        ``s`` [n_s] radii (0 … ``CRATER_REACH``), ``tau`` [n_τ] states (0 … ``TAU_MAX``,
        uniform in √τ), ``profile`` [n_τ, n_s] U(s, τ) tapered to zero at the reach, and
        ``depth`` [n_τ] rim-to-floor depth max U − U(0) as a fraction of fresh.

    """
    s = np.arange(0.0, _S_DOMAIN + _DS / 2, _DS)
    bands = _laplacian_bands(s)
    tau = TAU_MAX * np.linspace(0.0, 1.0, _TAU_POINTS) ** 2
    z = unit_profile(s, rim_fraction)
    rows, now = [z], 0.0
    for target in tau[1:]:
        while now < target - 1e-15:
            dt = min(target - now, max(2e-6, 0.02 * now))
            z = _step(z, dt, 1.0 if now < 1e-4 else 0.5, bands)
            now += dt
        rows.append(z)
    full = np.array(rows)
    depth = full.max(axis=1) - full[:, 0]  # the fresh depth is u(1) − u(0) = 1
    keep = s <= CRATER_REACH + 1e-9
    taper = np.clip((CRATER_REACH - s[keep]) / (CRATER_REACH - TAPER_FROM), 0.0, 1.0)
    window = np.sin(0.5 * np.pi * taper) ** 2
    return s[keep], tau, full[:, keep] * window, depth


def depth_fraction(tau: Array) -> Array:
    """Rim-to-floor depth of a crater in state τ over its fresh depth (1 at τ = 0)."""
    _, grid, _, depth = diffusion_table()
    return np.interp(np.asarray(tau, dtype=np.float64), grid, depth)


def lifetime(visible: float) -> float:
    """τ_life: the state at which the depth has fallen to ``visible`` of fresh (0 for 1)."""
    if visible >= 1.0:
        return 0.0
    _, grid, _, depth = diffusion_table()
    if visible < depth[-1]:
        raise ValueError(f"visible fraction {visible} is below the table's {depth[-1]:.3f}")
    return float(np.interp(-visible, -depth, grid))  # depth falls monotonically


def degradation_class(fraction: Array) -> NDArray[np.int64]:
    """0 fresh, 1 degraded, 2 heavily degraded, from the depth over fresh depth."""
    fraction = np.asarray(fraction, dtype=np.float64)
    return (fraction < CLASS_BOUNDS[0]).astype(np.int64) + (fraction < CLASS_BOUNDS[1])


def degraded_row(tau: float) -> tuple[Array, Array]:
    """The radii and U(·, τ) of one state, linear in √τ between the table's rows."""
    grid_s, grid_tau, table, _ = diffusion_table()
    ft = np.sqrt(min(max(float(tau), 0.0), TAU_MAX) / TAU_MAX) * (len(grid_tau) - 1)
    k = min(int(ft), len(grid_tau) - 2)
    w = ft - k
    return grid_s, table[k] * (1.0 - w) + table[k + 1] * w


def degraded_profile(s: Array, tau: Array) -> Array:
    """U(s, τ) per unit fresh depth, bilinear in (√τ, s) on the table; 0 beyond the reach."""
    grid_s, grid_tau, table, _ = diffusion_table()
    s = np.asarray(s, dtype=np.float64)
    fs = np.clip(s / _DS, 0.0, len(grid_s) - 1.0)
    i = np.minimum(fs.astype(np.int64), len(grid_s) - 2)
    ws = fs - i
    ft = np.sqrt(np.clip(np.asarray(tau, dtype=np.float64), 0.0, TAU_MAX) / TAU_MAX) * (
        len(grid_tau) - 1
    )
    k = np.minimum(ft.astype(np.int64), len(grid_tau) - 2)
    wt = ft - k
    near = table[k, i] * (1.0 - ws) + table[k, i + 1] * ws
    far = table[k + 1, i] * (1.0 - ws) + table[k + 1, i + 1] * ws
    return np.where(s < CRATER_REACH, near * (1.0 - wt) + far * wt, 0.0)
