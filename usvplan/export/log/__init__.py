"""The run log: ``run.mcap`` with Foxglove's well-known schemas, opened as it is by Foxglove.

:mod:`.mcap_log` (the channels and the writer), :mod:`.foxglove_messages` (payloads and their
official JSON Schemas, shipped in ``foxglove_schemas/``), :mod:`.chart_outline` (the obstacles as
exact polygons for the Map panel).

Imports the planner's values and :mod:`usvplan.export.palette`; never missions or figures.
"""
