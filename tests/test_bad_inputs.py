"""A battery of bad inputs: every case ends in success or in exit 2 with one line.

Each case builds its inputs in a fresh folder, runs ``usvplan`` in-process, and
checks: exit 0 or 2 as expected; on 2, exactly one stderr line naming the input,
no traceback; and no partial file left anywhere in the folder.
"""

from __future__ import annotations

import json
import os
import struct
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.conftest import assert_one_line_error
from usvplan.chart.bundled import bundled_map_path

Setup = Callable[[Path], None]


@dataclass(frozen=True)
class Case:
    name: str
    argv: tuple[str, ...]
    code: int = 2
    needles: tuple[str, ...] = ()
    setup: Setup | None = None
    outputs: tuple[str, ...] = field(default=())  # files that must exist after success


def _png_header(width: int, height: int) -> bytes:
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    chunk = b"IHDR" + ihdr
    return b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + chunk + struct.pack(
        ">I", zlib.crc32(chunk)
    )


def _write(name: str, data: bytes | str) -> Setup:
    def setup(d: Path) -> None:
        path = d / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(data, str):
            path.write_text(data)
        else:
            path.write_bytes(data)

    return setup


def _image(name: str, image: np.ndarray) -> Setup:
    def setup(d: Path) -> None:
        assert cv2.imwrite(str(d / name), image)

    return setup


def _river(h: int = 60, w: int = 80) -> np.ndarray:
    img = np.zeros((h, w, 3), np.uint8)
    img[:] = (60, 160, 60)  # BGR green land
    img[h // 3 : 2 * h // 3, :] = (220, 140, 40)  # blue river
    return img


def _both(*setups: Setup) -> Setup:
    def setup(d: Path) -> None:
        for s in setups:
            s(d)

    return setup


def _copy_map(name: str, as_name: str | None = None) -> Setup:
    def setup(d: Path) -> None:
        src = bundled_map_path(name)
        (d / (as_name or src.name)).write_bytes(src.read_bytes())

    return setup


def _ingested(name: str) -> Setup:
    """A .grid.npz of a bundled text map, made with the real ingest."""

    def setup(d: Path) -> None:
        from usvplan.chart.ingest import ingest_chart
        from usvplan.chart.store import save_grid

        save_grid(ingest_chart(bundled_map_path(name)).grid, d / "m.grid.npz")

    return setup


def _tampered_npz(d: Path) -> None:
    _ingested("paper_20x20")(d)
    data = dict(np.load(d / "m.grid.npz"))
    data["coordination"] = data["coordination"][:5]
    np.savez(d / "m.grid.npz", **data)


def _old_version_npz(d: Path) -> None:
    _ingested("paper_20x20")(d)
    data = dict(np.load(d / "m.grid.npz"))
    meta = json.loads(str(data["meta"]))
    meta["format_version"] = 0
    data["meta"] = np.array(json.dumps(meta))
    np.savez(d / "m.grid.npz", **data)


def _fleet_json(followers: list[dict[str, object]]) -> Setup:
    return _write("fleet.json", json.dumps({"name": "custom", "followers": followers}))


def _many_followers(n: int) -> list[dict[str, object]]:
    return [{"name": f"f{i}", "angle_deg": 180.0, "distance": 1.0 + i} for i in range(n)]


P20 = ("plan", "m.grid.npz", "--ants", "5", "--iterations", "3", "--no-log", "--no-figures")
P20_SETUP = _ingested("paper_20x20")

CASES: list[Case] = [
    # --- ingest: files ---
    Case("ingest missing file", ("ingest", "nope.png"), needles=("nope.png",)),
    Case("ingest not an image", ("ingest", "a.png"), needles=("a.png",),
         setup=_write("a.png", "hello, not a picture\n")),
    Case("ingest zero bytes", ("ingest", "z.png"), needles=("z.png",), setup=_write("z.png", b"")),
    Case("ingest truncated png", ("ingest", "t.png"), needles=("t.png",),
         setup=lambda d: (d / "t.png").write_bytes(_truncated_png())),
    Case("ingest huge header", ("ingest", "h.png"), needles=("h.png",),
         setup=_write("h.png", _png_header(100_000, 100_000) + b"\0" * 64)),
    Case("ingest zero-size header", ("ingest", "zs.png"), needles=("zs.png",),
         setup=_write("zs.png", _png_header(0, 0) + b"\0" * 64)),
    Case("ingest corrupt jpeg", ("ingest", "c.jpg"), needles=("c.jpg",),
         setup=_write("c.jpg", b"\xff\xd8\xff\xe0" + b"\x13" * 200)),
    Case("ingest wrong extension", ("ingest", "river.jpg", "-o", "out.grid.npz"), code=0,
         setup=lambda d: (d / "river.jpg").write_bytes(cv2.imencode(".png", _river())[1].tobytes()),
         outputs=("out.grid.npz",)),
    Case("ingest all land", ("ingest", "land.png"), needles=("land.png", "water"),
         setup=_image("land.png", np.full((40, 40, 3), (60, 160, 60), np.uint8))),
    Case("ingest all water", ("ingest", "sea.png", "-o", "sea.grid.npz"), code=0,
         setup=_image("sea.png", np.full((40, 40, 3), (220, 140, 40), np.uint8)),
         outputs=("sea.grid.npz",)),
    Case("ingest single pixel", ("ingest", "px.png", "--cell-px", "1", "-o", "px.grid.npz"),
         code=0, setup=_image("px.png", np.full((1, 1, 3), (220, 140, 40), np.uint8)),
         outputs=("px.grid.npz",)),
    Case("ingest single pixel, big cell", ("ingest", "px.png", "--cell-px", "4"),
         needles=("px.png",),
         setup=_image("px.png", np.full((1, 1, 3), (220, 140, 40), np.uint8))),
    Case("ingest cell bigger than chart", ("ingest", "r.png", "--cell-px", "500"),
         needles=("r.png",), setup=_image("r.png", _river())),
    # --- ingest: options ---
    Case("ingest rate 0", ("ingest", "r.png", "--expansion-rate", "0"), needles=("rate",),
         setup=_image("r.png", _river())),
    Case("ingest rate above 1", ("ingest", "r.png", "--expansion-rate", "1.5"), needles=("rate",),
         setup=_image("r.png", _river())),
    Case("ingest rate nan", ("ingest", "r.png", "--expansion-rate", "nan"), needles=("nan",),
         setup=_image("r.png", _river())),
    Case("ingest negative clearance", ("ingest", "r.png", "--clearance-m", "-1"),
         needles=("clearance",), setup=_image("r.png", _river())),
    Case("ingest inverted bounds", ("ingest", "r.png", "--bounds", "30.6,114.3,30.5,114.4"),
         needles=("bounds",), setup=_image("r.png", _river())),
    Case("ingest out-of-range bounds", ("ingest", "r.png", "--bounds", "30.5,114.3,95,114.4"),
         needles=("bounds",), setup=_image("r.png", _river())),
    Case("ingest bounds not numbers", ("ingest", "r.png", "--bounds", "a,b,c,d"),
         needles=("bounds",), setup=_image("r.png", _river())),
    Case("ingest malformed world file", ("ingest", "r.png"), needles=("r.pgw",),
         setup=_both(_image("r.png", _river()), _write("r.pgw", "1.0\n0\nzero\n"))),
    Case("ingest world file missing", ("ingest", "r.png", "--world-file", "none.pgw"),
         needles=("none.pgw",), setup=_image("r.png", _river())),
    Case("ingest unknown crs", ("ingest", "r.png", "--bounds", "30.5,114.3,30.6,114.4",
                                "--crs", "EPSG:99999999"),
         needles=("EPSG:99999999",), setup=_image("r.png", _river())),
    Case("ingest cell-px and cell-m", ("ingest", "r.png", "--cell-px", "2", "--cell-m", "5"),
         setup=_image("r.png", _river())),
    Case("ingest output not writable", ("ingest", "r.png", "-o", "r.png/x.grid.npz"),
         needles=("x.grid.npz",), setup=_image("r.png", _river())),
    Case("ingest ragged text grid", ("ingest", "g.txt"), needles=("g.txt",),
         setup=_write("g.txt", "....\n...\n....\n")),
    Case("ingest bad text character", ("ingest", "g.txt"), needles=("g.txt",),
         setup=_write("g.txt", "..x.\n....\n")),
    Case("ingest bad movingai header", ("ingest", "g.map"), needles=("g.map",),
         setup=_write("g.map", "type octile\nheight 2\nwidth three\nmap\n...\n...\n")),
    Case("ingest movingai map", ("ingest", "arena.map", "-o", "a.grid.npz"), code=0,
         setup=_copy_map("movingai/arena.map", "arena.map"), outputs=("a.grid.npz",)),
    # --- plan: grids ---
    Case("plan missing grid", ("plan", "none.grid.npz"), needles=("none.grid.npz",)),
    Case("plan corrupt grid", ("plan", "c.grid.npz"), needles=("c.grid.npz",),
         setup=_write("c.grid.npz", b"PK\x03\x04 not really a zip")),
    Case("plan tampered grid", ("plan", "m.grid.npz"), needles=("m.grid.npz",),
         setup=_tampered_npz),
    Case("plan old grid version", ("plan", "m.grid.npz"), needles=("m.grid.npz", "version"),
         setup=_old_version_npz),
    # --- plan: start and goal ---
    Case("plan start on land", (*P20, "--start-cell", "1,3"), needles=("start", "water"),
         setup=P20_SETUP),
    Case("plan goal off chart", (*P20, "--goal-cell", "40,40"), needles=("goal",),
         setup=P20_SETUP),
    Case("plan start negative cell", (*P20, "--start-cell", "-1,0"), needles=("start",),
         setup=P20_SETUP),
    Case("plan start not a cell", (*P20, "--start-cell", "a,b"), needles=("start-cell",),
         setup=P20_SETUP),
    Case("plan latlon on text grid", (*P20, "--start", "30.5,114.3"),
         needles=("geo-referenced",), setup=P20_SETUP),
    Case("plan latlon off chart", ("plan", "--start", "10.0,10.0", "--no-log", "--no-figures",
                                   "--ants", "3", "--iterations", "2"),
         needles=("start", "off the chart")),
    Case("plan latlon out of range", ("plan", "--start", "95,10"), needles=("95",)),
    Case("plan different water regions", ("plan", "m.grid.npz", "--start-cell", "0,0",
                                          "--goal-cell", "0,4"),
         needles=("region",),
         setup=_both(_write("g.txt", "..@..\n..@..\n..@..\n"),
                     lambda d: _ingest_to(d, "g.txt"))),
    Case("plan start inside clearance", ("plan", "cl.grid.npz", "--start-cell", "0,0",
                                         "--goal-cell", "5,5"),
         needles=("start",),
         setup=lambda d: _clearance_grid(d)),
    # --- plan: fleets ---
    Case("plan unknown fleet", (*P20, "--fleet", "armada"), needles=("armada",),
         setup=P20_SETUP),
    Case("plan missing fleet file", (*P20, "--fleet", "nope.json"), needles=("nope.json",),
         setup=P20_SETUP),
    Case("plan malformed fleet json", (*P20, "--fleet", "fleet.json"), needles=("fleet.json",),
         setup=_both(P20_SETUP, _write("fleet.json", "{not json"))),
    Case("plan fleet of 100", (*P20, "--fleet", "fleet.json"), needles=("fleet.json",),
         setup=_both(P20_SETUP, _fleet_json(_many_followers(99)))),
    Case("plan fleet json wrong type", (*P20, "--fleet", "fleet.json"), needles=("fleet.json",),
         setup=_both(P20_SETUP, _write("fleet.json", "[1, 2, 3]"))),
    Case("plan fleet json nan angle", (*P20, "--fleet", "fleet.json"), needles=("fleet.json",),
         setup=_both(P20_SETUP, _write(
             "fleet.json", '{"followers": [{"name": "a", "angle_deg": NaN, "distance": 1}]}'))),
    Case("plan fleet json duplicate names", (*P20, "--fleet", "fleet.json"),
         needles=("fleet.json",),
         setup=_both(P20_SETUP, _fleet_json([
             {"name": "a", "angle_deg": 180, "distance": 1},
             {"name": "a", "angle_deg": 90, "distance": 1}]))),
    Case("plan formation wider than the passage",
         ("plan", "m.grid.npz", "--fleet", "triangle", "--spacing-cells", "8", "--ants", "8",
          "--iterations", "4", "--no-log", "--no-figures", "--out", "run"),
         code=0, setup=_ingested("formation_4_narrow"), outputs=("run/summary.json",)),
    Case("plan formation wider than the chart",
         ("plan", "m.grid.npz", "--fleet", "triangle", "--spacing-cells", "30"),
         needles=("spacing",), setup=_ingested("formation_4_narrow")),
    Case("plan fleet of 0 followers", (*P20, "--fleet", "fleet.json", "--out", "run"), code=0,
         setup=_both(P20_SETUP, _fleet_json([])), outputs=("run/summary.json",)),
    # --- plan: colony parameters ---
    Case("plan ants 0", (*P20, "--ants", "0"), needles=("ants",), setup=P20_SETUP),
    Case("plan ants negative", (*P20, "--ants", "-3"), needles=("ants",), setup=P20_SETUP),
    Case("plan ants nan", (*P20, "--ants", "nan"), needles=("ants",), setup=P20_SETUP),
    Case("plan ants huge", (*P20, "--ants", "1000000000"), needles=("ants",), setup=P20_SETUP),
    Case("plan iterations 0", (*P20, "--iterations", "0"), needles=("iterations",),
         setup=P20_SETUP),
    Case("plan iterations huge", (*P20, "--iterations", "1000000000"),
         needles=("iterations",), setup=P20_SETUP),
    Case("plan evaporation 2", (*P20, "--evaporation", "2"), needles=("evaporation",),
         setup=P20_SETUP),
    Case("plan beta nan", (*P20, "--beta", "nan"), needles=("beta",), setup=P20_SETUP),
    Case("plan seed negative", (*P20, "--seed", "-1"), needles=("seed",), setup=P20_SETUP),
    Case("plan lambda 1", (*P20, "--lam", "1"), needles=("lam",), setup=P20_SETUP),
    Case("plan spacing negative", (*P20, "--spacing-m", "-5"), needles=("spacing",),
         setup=P20_SETUP),
    # --- plan: outputs ---
    Case("plan out exists", (*P20, "--out", "run"), needles=("run", "--force"),
         setup=_both(P20_SETUP, lambda d: (d / "run").mkdir())),
    Case("plan out exists, forced", (*P20, "--out", "run", "--force"), code=0,
         setup=_both(P20_SETUP, lambda d: (d / "run").mkdir()), outputs=("run/summary.json",)),
    Case("plan out under a file", (*P20, "--out", "m.grid.npz/run"), needles=("run",),
         setup=P20_SETUP),
    Case("plan odd vessel names", (*P20, "--fleet", "fleet.json", "--out", "run"), code=0,
         setup=_both(P20_SETUP, _fleet_json([
             {"name": "../../evil", "angle_deg": 180, "distance": 1},
             {"name": "a/b\\c:d", "angle_deg": 90, "distance": 1}])),
         outputs=("run/summary.json",)),
    # --- check / simulate / upload ---
    Case("check missing run", ("check", "missions/nope"), needles=("nope",)),
    Case("check corrupt summary", ("check", "run"), needles=("summary.json",),
         setup=_write("run/summary.json", "{broken")),
    Case("check empty run folder", ("check", "run"), needles=("run",),
         setup=lambda d: (d / "run").mkdir()),
    Case("simulate missing run", ("simulate", "missions/nope"), needles=("nope",)),
    Case("simulate corrupt summary", ("simulate", "run"), needles=("summary.json",),
         setup=_write("run/summary.json", "[]")),
    Case("upload bad connect", ("upload", "run", "--connect", "leader"), needles=("leader",),
         setup=lambda d: (d / "run").mkdir()),
    Case("upload missing run", ("upload", "missions/nope", "--connect", "a=udpout:127.0.0.1:9"),
         needles=("nope",)),
    Case("check mangled waypoints", ("check", "run"), needles=("leader.waypoints",),
         setup=lambda d: _damaged_run(d, "leader.waypoints", b"QGC WPL 110\n0 1 2\n")),
    Case("check missing grid copy", ("check", "run"), needles=("grid.npz",),
         setup=lambda d: _damaged_run(d, "grid.npz", None)),
    Case("simulate missing grid copy", ("simulate", "run"), needles=("grid.npz",),
         setup=lambda d: _damaged_run(d, "grid.npz", None)),
    Case("check truncated plan file", ("check", "run"), needles=("follower1.plan",),
         setup=lambda d: _damaged_run(d, "follower1.plan", b'{"fileType": "Pl')),
    # --- usage ---
    Case("unknown command", ("sail",), needles=("sail",)),
    Case("unknown option", ("plan", "--warp", "9"), needles=("--warp",)),
]


def _damaged_run(d: Path, name: str, data: bytes | None) -> None:
    """A real small triangle run on the bundled chart with one file replaced or removed."""
    from usvplan.cli.main import main

    assert main(["plan", "--fleet", "triangle", "--ants", "6", "--iterations", "3", "--quiet",
                 "--no-log", "--no-figures", "--no-simulate", "--out", str(d / "run")]) == 0
    if data is None:
        (d / "run" / name).unlink()
    else:
        (d / "run" / name).write_bytes(data)


def _truncated_png() -> bytes:
    noisy = np.random.default_rng(0).integers(0, 255, (120, 160, 3), dtype=np.uint8)
    data = cv2.imencode(".png", noisy)[1].tobytes()
    return data[: len(data) // 2]


def _ingest_to(d: Path, name: str) -> None:
    from usvplan.chart.ingest import ingest_chart
    from usvplan.chart.store import save_grid

    save_grid(ingest_chart(d / name).grid, d / "m.grid.npz")


def _clearance_grid(d: Path) -> None:
    """A chart whose left edge is land; 30 m clearance at 10 m px closes the first columns."""
    from usvplan.chart.ingest import ingest_chart
    from usvplan.chart.store import save_grid

    img = np.full((60, 60, 3), (220, 140, 40), np.uint8)
    img[:, :6] = (60, 160, 60)
    cv2.imwrite(str(d / "cl.png"), img)
    result = ingest_chart(d / "cl.png", cell_px=6, clearance_m=30.0,
                          bounds=(30.5, 114.3, 30.5 + 60 * 9e-5, 114.3 + 60 * 1.04e-4))
    save_grid(result.grid, d / "cl.grid.npz")


def test_battery_has_at_least_fifty_cases():
    assert len(CASES) >= 50
    assert len({c.name for c in CASES}) == len(CASES)


def _tree(d: Path) -> set[str]:
    return {str(p.relative_to(d)) for p in d.rglob("*")}


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_bad_input_case(case: Case, tmp_path: Path, run_cli, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    if case.setup is not None:
        case.setup(tmp_path)
        capsys.readouterr()  # the setup's output (a first-run compile note) is not the case's
    before = _tree(tmp_path)
    result = run_cli(*case.argv, *(["--quiet"] if case.argv[0] == "plan" else []))
    assert "Traceback" not in result.err
    if case.code == 2:
        assert_one_line_error(result, *case.needles)
        assert _tree(tmp_path) == before, "a failed command left files behind"
    else:
        assert result.code == 0, result.err
        for name in case.outputs:
            assert (tmp_path / name).exists(), name
    leftovers = [p for p in _tree(tmp_path) if ".partial-" in p or p.endswith(".tmp")]
    assert not leftovers
    if case.name == "plan odd vessel names":
        names = os.listdir(tmp_path / "run")
        assert all("/" not in n and "\\" not in n and not n.startswith("..") for n in names)
        assert {p.name for p in tmp_path.iterdir()} >= {"run", "m.grid.npz", "fleet.json"}
        assert not (tmp_path.parent / "evil.waypoints").exists()
