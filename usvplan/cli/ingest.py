"""``usvplan ingest CHART``: chart image or text grid -> ``STEM.grid.npz`` + ``STEM.grid.png``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from usvplan.cli.options import bounds_arg, finite_float, positive_float
from usvplan.errors import OutputError
from usvplan.fileio import write_bytes_atomic

if TYPE_CHECKING:  # the chart stage (cv2, pyproj) loads only when ingest runs
    from usvplan.chart.ingest import IngestResult


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``ingest`` to the command parsers."""
    parser = sub.add_parser(
        "ingest",
        help="turn a chart image or text grid into an occupancy grid (.grid.npz + preview)",
        description="Binarise a chart (PNG/JPEG/TIFF, or a Moving AI .map / .txt grid) into "
        "water and land, tile it into square cells, apply the obstacle expansion rate "
        "(paper 2.1) and the clearance, and write OUT.grid.npz with a preview OUT.grid.png.",
    )
    parser.add_argument("chart", metavar="CHART", type=Path, help="chart image or text grid")
    parser.add_argument(
        "-o", "--output", metavar="OUT.grid.npz", type=Path, default=None,
        help="grid file to write (default: charts/STEM.grid.npz under the current folder); "
        "the preview goes beside it, .npz replaced by .png (OUT.grid.png)",
    )
    size = parser.add_mutually_exclusive_group()
    size.add_argument(
        "--cell-px", metavar="N", type=positive_float, default=None,
        help="cell edge in pixels along x; along y the same metre length (default: the fewest "
        "whole pixels keeping the grid within 200 cells a side, 3 px on the bundled chart)",
    )
    size.add_argument(
        "--cell-m", metavar="M", type=positive_float, default=None,
        help="cell edge in metres (default: from --cell-px)",
    )
    parser.add_argument(
        "--expansion-rate", metavar="R", type=finite_float, default=0.05,
        help="obstacle expansion rate in (0, 1]: a cell is an obstacle when at least this share "
        "of its area is land (default: 0.05)",
    )
    parser.add_argument(
        "--clearance-m", metavar="C", type=finite_float, default=0.0,
        help="safety margin in metres: land grows by C m at pixel resolution before the cells "
        "are formed (default: 0)",
    )
    geo = parser.add_mutually_exclusive_group()
    geo.add_argument(
        "--world-file", metavar="F", type=Path, default=None,
        help="world file (A D B E C F) to use (default: CHART's .pgw/.pngw/.jgw/.tfw/.wld beside "
        "it, else a GeoTIFF's own tags with their EPSG code, else none: 1 px = 1 m)",
    )
    geo.add_argument(
        "--bounds", metavar="S,W,N,E", type=bounds_arg, default=None,
        help="north-up chart extent in --crs coordinates (degrees for EPSG:4326; default: none)",
    )
    parser.add_argument(
        "--crs", metavar="EPSG:NNNN", default="EPSG:4326",
        help="CRS of the world file or bounds, e.g. EPSG:3857 or a UTM zone such as EPSG:32650 "
        "(default: EPSG:4326)",
    )
    parser.add_argument(
        "--water-colour", metavar="COLOUR", action="append", default=None,
        help="a water colour as #rrggbb or r,g,b (repeatable; default: automatic)",
    )
    parser.add_argument(
        "--land-colour", metavar="COLOUR", action="append", default=None,
        help="a land colour as #rrggbb or r,g,b (repeatable; default: automatic)",
    )
    parser.add_argument(
        "--max-megapixels", metavar="MP", type=positive_float, default=200.0,
        help="refuse images whose header claims more million pixels (default: 200)",
    )
    parser.set_defaults(run=run)


def output_paths(chart: Path, output: Path | None) -> tuple[Path, Path]:
    """Where the grid and its preview go: ``charts/STEM.grid.npz`` under the cwd by default."""
    grid_path = output if output is not None else Path("charts") / f"{chart.stem}.grid.npz"
    name = grid_path.name
    stem = name[: -len(".npz")] if name.lower().endswith(".npz") else name
    return grid_path, grid_path.with_name(f"{stem}.png")


def summary_lines(chart: Path, result: IngestResult) -> list[str]:
    """The printed summary (grid size, cell size px and m, water fraction, regions)."""
    grid = result.grid
    if result.image_size_px is None:
        what = f"text grid, {result.cols}x{result.rows} cells"
        cell = "1 cell = 1 m (text grid)"
    else:
        w, h = result.image_size_px
        where = result.georef_source
        crs = grid.georef.crs if grid.georef is not None else "no CRS: 1 px taken as 1 m"
        what = f"{result.palette} chart, {w}x{h} px, geo-reference: {where} ({crs})"
        cell = (
            f"{result.cell_px_x:.4g} x {result.cell_px_y:.4g} px, "
            f"{result.cell_size_m:.3f} m square"
        )
    start, goal = (
        "none" if c is None else f"{c.row},{c.col}" for c in (grid.default_start, grid.default_goal)
    )
    return [
        f"ingested {chart} ({what})",
        f"  grid            {result.rows} rows x {result.cols} cols",
        f"  cell size       {cell}",
        f"  expansion rate  {grid.expansion_rate:g}, clearance {grid.clearance_m:g} m",
        f"  water fraction  {100 * result.water_fraction:.1f} % of cells free "
        f"({100 * result.pixel_water_fraction:.1f} % of the chart is water)",
        f"  water regions   {result.water_regions} connected "
        f"(largest holds {100 * result.largest_region_share:.1f} % of free cells)",
        f"  T^h cells       {int(grid.coordination.sum())}",
        f"  default start   {start} (row,col), goal {goal}",
    ]


def run(args: argparse.Namespace) -> int:
    """Ingest the chart, print the summary, write the grid and preview."""
    from usvplan.chart.binarise import parse_colour
    from usvplan.chart.ingest import ingest_chart
    from usvplan.chart.preview import preview_png, render_preview
    from usvplan.chart.store import grid_to_bytes

    water = [parse_colour(c) for c in args.water_colour] if args.water_colour else None
    land = [parse_colour(c) for c in args.land_colour] if args.land_colour else None
    result = ingest_chart(
        args.chart,
        cell_px=args.cell_px,
        cell_m=args.cell_m,
        expansion_rate=args.expansion_rate,
        clearance_m=args.clearance_m,
        world_file=args.world_file,
        bounds=args.bounds,
        crs=args.crs,
        water_colours=water,
        land_colours=land,
        max_megapixels=args.max_megapixels,
    )
    grid_path, preview_path = output_paths(args.chart, args.output)
    grid_bytes = grid_to_bytes(result.grid)
    cell_px = None
    if result.cell_px_x is not None and result.cell_px_y is not None:
        cell_px = (result.cell_px_x, result.cell_px_y)
    preview = preview_png(
        render_preview(
            result.grid, result.thumbnail, chart_size_px=result.image_size_px, cell_px=cell_px
        )
    )
    existed = grid_path.exists()
    write_bytes_atomic(grid_path, grid_bytes)
    try:
        write_bytes_atomic(preview_path, preview)
    except OutputError:
        if not existed:
            grid_path.unlink(missing_ok=True)
        raise
    for line in summary_lines(args.chart, result):
        print(line)
    print(f"wrote {grid_path}")
    print(f"wrote {preview_path}")
    return 0
