"""The simulated vessel: an ArduPilot Rover boat on a real MAVLink link (``usvplan sim-boat``).

:mod:`.boat_model` (its body: a unicycle with line-of-sight guidance in a current),
:mod:`.pilot` (Rover's modes, arming and AUTO logic), :mod:`.missions` (the vehicle side of the
mission protocol), :mod:`.telemetry` (what it says of itself), :mod:`.config` (its options),
:mod:`.vehicle` (one boat on one link), :mod:`.launch` (boats as child processes),
:mod:`.tracking` (its tracking error, sailed offline: the plan's separation allowance).

Imports mission items and the link helpers from :mod:`usvplan.export.missions`; never the ground
station (:mod:`usvplan.sail`): the two are two ends of a radio link.
"""
