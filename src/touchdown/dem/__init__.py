"""Physical terrain from digital elevation models (DEMs): a synthetic lunar surface, its
hazard assessment (slope and roughness under the lander pad) and the mapping of hazards to
landing values. The generator that ties them together is the ``lunar`` entry of the terrain
registry (model §2); a GeoTIFF DEM becomes a terrain the same way. User documentation:
``docs/terrain.md``.

The pieces are separate on purpose:

- a DEM: :mod:`touchdown.dem.surface` (fractal base), :mod:`touchdown.dem.craters`,
  :mod:`touchdown.dem.rocks` (populations drawn by :mod:`touchdown.dem.powerlaw`, stamped by
  :mod:`touchdown.dem.stamp`; a crater's fresh shape is :mod:`touchdown.dem.crater_shape`, its
  degradation :mod:`touchdown.dem.degradation`), or a file through
  :mod:`touchdown.dem.geotiff`;
- its assessment: :mod:`touchdown.dem.hazard`;
- the value mapping: :mod:`touchdown.dem.value` (a registry, like the scores);
- DEM → terrain: :mod:`touchdown.dem.build`; the ``lunar`` generator and its parameters:
  :mod:`touchdown.dem.lunar`.

On top, like :mod:`touchdown.render` and the report: :mod:`touchdown.dem.pictures` (previews,
the ``show`` hazard row) and :mod:`touchdown.dem.report` (report product (h)). Nothing in the
model imports those two.
"""
