"""The grid preview PNG: lossless and compact."""

import cv2
import numpy as np

from usvplan.chart.bundled import default_grid
from usvplan.chart.preview import preview_png, render_preview


def test_the_default_charts_preview_is_lossless_and_compact():
    rgb = render_preview(default_grid(), None)  # as a run folder's grid.png
    png = preview_png(rgb)
    back = cv2.imdecode(np.frombuffer(png, dtype=np.uint8), cv2.IMREAD_COLOR)[:, :, ::-1]
    assert np.array_equal(back, rgb)  # every pixel as rendered
    # OpenCV's default zlib settings wrote this 1530x1530 preview in 1.1 MB
    assert len(png) < 200_000, len(png)
