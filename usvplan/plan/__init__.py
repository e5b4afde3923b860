"""The planner: a grid, a fleet and two cells in; every vessel's timed, checked track out.

Stages, each a subpackage of one job, in the order a plan runs them:

- :mod:`.colony`: LF-ACO's ant colony on the grid (paper sections 3-4, eq. 2-17).
- :mod:`.track`: the leader's and the fleet's routes from the colony's cells: TPOA pruning, the
  taut string, tangent arcs (paper section 5, eq. 20-25) and the clearance they keep.
- :mod:`.fleet`: the followers (paper section 4, eq. 18-19, and the track followers), the common
  clock and the orchestration of a whole plan (:func:`usvplan.plan.fleet.plan_fleet`).
- :mod:`.safety`: the exact checks (land, clearance, separation) and the simulated boats.

Ground shared by all of them, at this level: :mod:`.params` (the parameters as dataclasses),
:mod:`.moves` (8-connected moves and sight lines on the grid), :mod:`.formation` (the fleet's
shape, eq. 18-19) and :mod:`.jit` (the numba compile helper).

Imports: :mod:`usvplan.types`, :mod:`usvplan.frames`, :mod:`usvplan.errors` and
:mod:`usvplan.fileio`. Never chart readers, exporters, the CLI or plotting (import-linter's
``planner`` contract). Inside, the layers run fleet > track > safety | colony > the ground above
(``plan layers``).
"""
