"""GIS rasters read a window of rows at a time (issue 23 item 3): the same grid as one read."""

import numpy as np
import pytest
from gis_fixtures import depth_survey, write_raster

import usvplan.chart.gis.raster as raster
from usvplan.chart.gis.sources import GisOptions
from usvplan.chart.ingest import ingest_chart
from usvplan.chart.store import grid_to_bytes
from usvplan.errors import InputFileError


def _classes():
    classes = np.zeros((60, 120), dtype=np.uint8)  # 0 land, 1 river, 2 lake, 255 nodata
    classes[17:43, :] = 1
    classes[45:55, 10:30] = 2
    classes[0:5, :] = 255
    return classes


@pytest.mark.parametrize("kind", ["classes", "survey"])
def test_windows_of_rows_give_the_grid_of_one_read(tmp_path, monkeypatch, kind):
    if kind == "classes":
        path = write_raster(tmp_path / "classes.tif", _classes(), nodata=255)
        gis = GisOptions(water_values=(1.0, 2.0))
    else:
        path = write_raster(tmp_path / "survey.tif", depth_survey())
        gis = GisOptions(draft_m=1.0)
    whole = ingest_chart(path, cell_px=2.5, clearance_m=15.0, gis=gis)
    monkeypatch.setattr(raster, "WINDOW_PIXELS", 120 * 7)  # 7 rows a window
    windows = ingest_chart(path, cell_px=2.5, clearance_m=15.0, gis=gis)
    assert grid_to_bytes(windows.grid) == grid_to_bytes(whole.grid)
    assert windows.pixel_water_fraction == whole.pixel_water_fraction


def test_no_water_value_names_the_values_present(tmp_path, monkeypatch):
    monkeypatch.setattr(raster, "WINDOW_PIXELS", 120 * 7)
    path = write_raster(tmp_path / "classes.tif", _classes(), nodata=255)
    with pytest.raises(InputFileError, match=r"\(7\); values present: 0, 1, 2"):
        ingest_chart(path, cell_px=2, gis=GisOptions(water_values=(7.0,)))
