"""Deployable belief-space planners (model §12) and the bound on what any of them can reach.

Each reads only what the lander has: the belief (μ, σ), its cell and altitude, the problem
parameters and the sensor's predictive law of a look (:mod:`touchdown.deployable.predictive`).
``settings`` is numba-free; the searches compile on first use.
"""
