"""Write the small GIS example of the README: a river reach as water polygons, as an image
chart with a world file, and a depth survey (all in UTM 33N, EPSG:32633).

    python scripts/make_gis_example.py [FOLDER]      (default: gis_example)

Writes FOLDER/reach_water.geojson (the river with an island, and a lake), FOLDER/reach.png with
FOLDER/reach.pgw (the same water painted blue on green at 5 m a pixel) and
FOLDER/reach_survey.tif (depth below datum, 10 m pixels: a 4 m dredged channel north of the
island, 1.5 m elsewhere, a 0.5 m shoal, nodata on the banks). The geometry is the tests' reach
(tests/gis_fixtures.py), so the README's figures are the tested ones.
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np
from affine import Affine
from rasterio.features import rasterize

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from gis_fixtures import X0, Y0, depth_survey, river_geometry, write_raster, write_vector  # noqa: E402


def main(folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    write_vector(folder / "reach_water.geojson", [river_geometry()])
    write_raster(folder / "reach_survey.tif", depth_survey())
    water = rasterize([(river_geometry(), 1)], out_shape=(120, 240),
                      transform=Affine(5.0, 0.0, X0, 0.0, -5.0, Y0 + 600)).astype(bool)
    bgr = np.where(water[:, :, None], [200, 120, 40], [60, 160, 60]).astype(np.uint8)
    cv2.imwrite(str(folder / "reach.png"), bgr)
    (folder / "reach.pgw").write_text(f"5\n0\n0\n-5\n{X0 + 2.5}\n{Y0 + 600 - 2.5}\n")
    for name in ("reach_water.geojson", "reach.png", "reach.pgw", "reach_survey.tif"):
        print(f"wrote {folder / name}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("gis_example"))
