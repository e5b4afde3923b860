"""The default chart's grid shipped beside it: what a fresh ingest gives, used only for it."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from usvplan.chart import bundled
from usvplan.chart.store import grid_to_bytes


def test_the_shipped_grid_is_a_fresh_ingest_of_the_default_chart() -> None:
    shipped = bundled.shipped_grid_path(bundled.DEFAULT_CHART)
    assert shipped.is_file(), "the default chart's ingested grid is missing from the package"
    fresh = bundled.ingest_bundled_chart(bundled.DEFAULT_CHART)
    assert grid_to_bytes(bundled.default_grid()) == grid_to_bytes(fresh), (
        "charts/ingested/yangtze_fig15.grid.npz is stale (ingest, chart or sidecar changed): "
        "regenerate it with `usvplan ingest charts/yangtze_fig15.png --cell-px 3 "
        "--expansion-rate 0.05 -o charts/ingested/yangtze_fig15.grid.npz`"
    )


def test_a_changed_chart_is_ingested_again(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    copy = tmp_path / "charts"
    shutil.copytree(bundled.bundled_dir(), copy)
    image = copy / bundled.DEFAULT_CHART
    image.write_bytes(image.read_bytes() + b"\0")  # a trailing byte: same picture, new SHA-256
    monkeypatch.setattr(bundled, "bundled_dir", lambda: copy)
    grid = bundled.default_grid()
    shipped = bundled.shipped_grid_path(bundled.DEFAULT_CHART)
    assert shipped.is_file()
    from usvplan.chart.store import load_grid

    assert grid.source_sha256 != load_grid(shipped).source_sha256


def test_planning_on_the_default_chart_does_not_load_opencv(tmp_path: Path) -> None:
    code = (
        "import sys\n"
        "from pathlib import Path\n"
        "from usvplan.cli.resolve import resolve_grid\n"
        f"got = resolve_grid(None, search_dir=Path({str(tmp_path)!r}))\n"
        "print(got.grid.rows, got.chart_path.name, 'cv2' in sys.modules, 'skimage' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()  # fmt: skip
    assert out == ["170", bundled.DEFAULT_CHART, "False", "False"]
