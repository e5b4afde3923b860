"""Currents as input: a (rows, cols, 2) float32 field [u east, v north] m/s on a grid's cells.

One job a module: :mod:`.spec` (what the user asked for), :mod:`.field` (the field and its
source, put into a :class:`~usvplan.types.Grid`), :mod:`.place` (naming a cell in messages),
:mod:`.check` (a field is finite, plausible and covers the water), :mod:`.resample` (arrays in
any CRS onto the cells by area, rasterio), :mod:`.raster` (two-band GeoTIFF or anything GDAL
reads), :mod:`.netcdf` (CF NetCDF through xarray), :mod:`.ugrid` (a model mesh's faces onto
the cells by area), :mod:`.uniform`, :mod:`.estimate` (a
plausible steady flow when there is no model: an ESTIMATE), :mod:`.stem` (a cross-section no
vessel of a given speed can stem), :mod:`.load` (the entry: a spec and a grid to a field).

Imports :mod:`usvplan.types`, :mod:`usvplan.frames`, :mod:`usvplan.errors`,
:mod:`usvplan.chart.gis` (CRS names, the lazy GIS import) and :mod:`usvplan.chart.grid`;
rasterio, pyproj, xarray and scipy load only when their source is used. Never the planner, exporters
or the CLI: :func:`usvplan.chart.current.stem.unstemmable_section` takes the ground-speed law
(:func:`usvplan.plan.current.ground_speed_mps`) from its caller.
"""
