"""Physical terrain from digital elevation models (DEMs): a synthetic lunar surface, its
hazard assessment (slope and roughness under the lander pad) and the mapping of hazards to
landing values. The generator that ties them together is the ``lunar`` entry of the terrain
registry (SPEC §2); a GeoTIFF DEM becomes a terrain the same way (``dem_terrain``).

The three pieces are separate on purpose: :mod:`touchdown.dem.surface`,
:mod:`touchdown.dem.craters` and :mod:`touchdown.dem.rocks` make a DEM;
:mod:`touchdown.dem.hazard` assesses one; :mod:`touchdown.dem.value` maps the assessment to
Y; :mod:`touchdown.dem.lunar` draws a DEM from the grid's stream and builds the terrain.
"""
