"""The figures: the route on the chart, convergence and formation keeping, voyage figures.

:mod:`.run_figures` (the run's PNGs), :mod:`.voyage` (a voyage's PNGs), :mod:`.layout` (axes
placed by hand in inches), :mod:`.process` and :mod:`.worker` (the child process that draws
them while the run goes on, so matplotlib never loads in the planner's process).

Imports :mod:`usvplan.export.palette` and plain values; never missions or the log.
"""
