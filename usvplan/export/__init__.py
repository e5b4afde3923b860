"""What a run leaves on disk: missions for ground stations, the run log, figures, the summary.

:mod:`.missions` (``.waypoints``, ``.plan``, fences, upload and check), :mod:`.log` (``run.mcap``
for Foxglove), :mod:`.figures` (the PNGs, drawn by a child process), :mod:`.summary`
(``summary.json``), :mod:`.run` (one run into a folder that appears whole or not at all);
:mod:`.names` and :mod:`.palette` are shared by them.

Imports the planner and the chart; never the CLI, the ground station or the benchmarks.
"""
