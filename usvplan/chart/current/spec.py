"""What current the user asked for: a file, a uniform current, or an estimate (options).

Exactly one source per spec; :func:`usvplan.chart.current.load.current_field` turns it into a
field on a grid's cells.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from usvplan.errors import ParameterError
from usvplan.types import Cell, LatLon

#: Currents faster than this (m/s) are taken for a mistake (wrong units, a bad file): the
#: fastest tidal races run about 8 m/s, rivers rarely above 5.
MAX_PLAUSIBLE_MPS = 10.0


@dataclass(frozen=True, slots=True)
class CurrentSpec:
    """One current source (exactly one of ``path``, ``uniform_mps``, ``flow_mps`` is set).

    Attributes
    ----------
    path : Path or None
        A two-band raster or a CF NetCDF file (``--current FLOW``).
    bands : (str, str) or None
        The u (east) and v (north) bands of a raster (1-based numbers or band descriptions),
        or variables of a NetCDF file (``--current-bands U,V``).
    time : str or None
        The time step of a NetCDF file: an index (0 first) or an ISO time (the nearest step).
    crs : str or None
        CRS of a file that names none (``--current-crs``).
    uniform_mps, toward_deg : float or None
        A uniform current of this speed flowing toward this bearing (degrees clockwise from
        north).
    flow_mps : float or None
        An ESTIMATED flow: mid-channel speed (``--flow-mps``).
    flow_toward : LatLon or None
        Where the estimated flow goes (downstream), as a position...
    flow_toward_cell : Cell or None
        ... or a cell.
    """

    path: Path | None = None
    bands: tuple[str, str] | None = None
    time: str | None = None
    crs: str | None = None
    uniform_mps: float | None = None
    toward_deg: float | None = None
    flow_mps: float | None = None
    flow_toward: LatLon | None = None
    flow_toward_cell: Cell | None = None

    def __post_init__(self) -> None:
        if self.path is None and (self.bands or self.time is not None or self.crs):
            raise ParameterError("--current-bands, --current-time and --current-crs need "
                                 "--current FLOW")
        if (self.uniform_mps is None) != (self.toward_deg is None):
            raise ParameterError("--current-mps S and --current-toward DEG go together")
        if self.flow_mps is None and (self.flow_toward or self.flow_toward_cell):
            raise ParameterError("--flow-toward needs --flow-mps V")
        given = [self.path is not None, self.uniform_mps is not None, self.flow_mps is not None]
        if sum(given) != 1:
            raise ParameterError(
                "give one current: --current FLOW, --current-mps S with --current-toward DEG, "
                "or --flow-mps V with --flow-toward LAT,LON"
            )
        if self.uniform_mps is not None:
            _check_speed(self.uniform_mps, "--current-mps")
        if self.toward_deg is not None and not math.isfinite(self.toward_deg):
            raise ParameterError(f"--current-toward {self.toward_deg}: needs a finite bearing")
        if self.flow_mps is not None:
            _check_speed(self.flow_mps, "--flow-mps")
            if self.flow_toward is None and self.flow_toward_cell is None:
                raise ParameterError("--flow-mps V needs --flow-toward LAT,LON or "
                                     "--flow-toward-cell ROW,COL (where the water goes)")

    @property
    def kind(self) -> str:
        """``"file"``, ``"uniform"`` or ``"estimate"``."""
        if self.path is not None:
            return "file"
        return "uniform" if self.uniform_mps is not None else "estimate"


def _check_speed(value: float, option: str) -> None:
    if not (math.isfinite(value) and 0.0 <= value <= MAX_PLAUSIBLE_MPS):
        raise ParameterError(
            f"{option} {value:g}: a current speed must be in [0, {MAX_PLAUSIBLE_MPS:g}] m/s"
        )
