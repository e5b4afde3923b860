"""Missions for the ground station: MAVLink items, ``.waypoints``, QGC ``.plan``, fence, upload.

:mod:`.items` (the mission as MAVLink items), :mod:`.waypoints` (QGC WPL 110), :mod:`.qgc_plan`
(QGroundControl's JSON plan), :mod:`.fence` and :mod:`.fence_build` (the water geofence within
ArduPilot's limits), :mod:`.write` (every vessel's files for a run), :mod:`.upload` (the mission
protocol over MAVLink), :mod:`.signing` (MAVLink 2 signing of a link, for the ground station and
the sim-boat), :mod:`.check` (``usvplan check``).

Imports the planner and the chart; never the log or the figures.
"""
