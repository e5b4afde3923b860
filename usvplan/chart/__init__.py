"""Charts to occupancy grids: read, binarise, aggregate into cells, store (``usvplan ingest``).

:mod:`.read` (images and text grids), :mod:`.binarise` (water against land by colour),
:mod:`.grid` (cells, the expansion rate, T^h), :mod:`.result` (what every reader's grid is checked
for), :mod:`.ingest` (the entry, :func:`~usvplan.chart.ingest.ingest_chart`), :mod:`.store`
(``.grid.npz``), :mod:`.bundled` (the charts that ship), :mod:`.preview`; GIS sources in
:mod:`.gis`.

Imports :mod:`usvplan.types`, :mod:`usvplan.frames`, :mod:`usvplan.errors`,
:mod:`usvplan.fileio`; never the planner, exporters or the CLI.
"""
