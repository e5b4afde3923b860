"""GIS charts: water or land polygons, class rasters and depth surveys, in their own CRS.

:mod:`.vector` and :mod:`.raster` read (pyogrio, rasterio; imported only when a GIS source is
ingested), :mod:`.cellframe` lays cells square in metres, :mod:`.overlay` takes the exact area
share of land per cell (shapely), :mod:`.depth` turns a survey and a draft into shallow cells,
:mod:`.ingest` builds the grid.

Imports :mod:`usvplan.chart`'s readers and :mod:`usvplan.chart.result`; :mod:`usvplan.chart.ingest`
imports it, never the other way round.
"""
