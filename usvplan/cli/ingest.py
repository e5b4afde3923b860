"""``usvplan ingest CHART``: chart image, text grid or GIS file -> ``STEM.grid.npz`` + preview."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from usvplan.cli.current_options import add_current_options, current_line, current_spec
from usvplan.cli.options import bounds_arg, finite_float, non_negative_float, positive_float
from usvplan.errors import OutputError
from usvplan.fileio import existing_input, write_bytes_atomic

if TYPE_CHECKING:  # the chart stage (cv2, pyproj, GIS libraries) loads only when ingest runs
    from usvplan.chart.result import IngestResult
    from usvplan.types import Grid


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``ingest`` to the command parsers."""
    parser = sub.add_parser(
        "ingest",
        help="turn a chart image, text grid or GIS file into an occupancy grid (.grid.npz + "
        "preview)",
        description="Binarise a chart (PNG/JPEG/TIFF, or a Moving AI .map / .txt grid) into "
        "water and land, or read GIS water/land polygons (.gpkg .shp .geojson .fgb) or a "
        "geo-referenced raster (classes or depth), tile it into square cells, apply the "
        "obstacle expansion rate (paper 2.1), the clearance and an optional depth survey with "
        "the fleet's draft, and write OUT.grid.npz with a preview OUT.grid.png.",
    )
    parser.add_argument(
        "chart", metavar="CHART", type=Path,
        help="chart image, text grid, vector file of polygons, or geo-referenced raster",
    )
    parser.add_argument(
        "-o", "--output", metavar="OUT.grid.npz", type=Path, default=None,
        help="grid file to write (default: charts/STEM.grid.npz under the current folder); "
        "the preview goes beside it, .npz replaced by .png (OUT.grid.png)",
    )
    size = parser.add_mutually_exclusive_group()
    size.add_argument(
        "--cell-px", metavar="N", type=positive_float, default=None,
        help="cell edge in pixels (images, rasters) along x; along y the same metre length "
        "(default: the fewest whole pixels keeping the grid within 200 cells a side, 3 px on the "
        "bundled chart)",
    )
    size.add_argument(
        "--cell-m", metavar="M", type=positive_float, default=None,
        help="cell edge in metres (default: from --cell-px; vector charts: a round size "
        "keeping the grid within 200 cells a side)",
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
        help="north-up chart extent in --crs coordinates (degrees for EPSG:4326; default: none; "
        "vector charts: the layer's bounds)",
    )
    parser.add_argument(
        "--crs", metavar="EPSG:NNNN", default=None,
        help="CRS of the world file or bounds, e.g. EPSG:3857 or a UTM zone such as EPSG:32650 "
        "(default: EPSG:4326); for vector charts, a projected --crs is also the grid's CRS "
        "(default: the UTM zone of the centre)",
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
        help="refuse images and rasters whose header claims more million pixels, and vector "
        "charts of more million cells (default: 200)",
    )
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    _add_gis_options(parser)
    add_current_options(parser, replaces=False)
    parser.set_defaults(run=run)


def _add_gis_options(parser: argparse.ArgumentParser) -> None:
    """The options of GIS sources and the depth survey."""
    gis = parser.add_argument_group("GIS sources and depth")
    gis.add_argument(
        "--layer", metavar="NAME", default=None,
        help="vector layer to read (default: the file's only polygon layer)",
    )
    gis.add_argument(
        "--polygons", choices=("water", "land"), default=None,
        help="what the vector polygons are (default: water when the layer or file name says "
        "water, river, lake...; else required)",
    )
    gis.add_argument(
        "--water-values", metavar="V1,V2", type=_values_arg, default=(),
        help="band values that are water in a class raster CHART (others and nodata are land)",
    )
    gis.add_argument(
        "--depth", metavar="SURVEY.tif", type=Path, default=None,
        help="depth survey raster (metres below datum, positive down) laid over CHART",
    )
    gis.add_argument(
        "--draft-m", metavar="D", type=positive_float, default=None,
        help="the fleet's draft in metres: water shallower than D + U (or without survey data) "
        "counts as land under the expansion rate; needs --depth, or CHART a depth survey",
    )
    gis.add_argument(
        "--under-keel-m", metavar="U", type=non_negative_float, default=0.0,
        help="under-keel clearance in metres kept below the hull (default: 0)",
    )


def _values_arg(text: str) -> tuple[float, ...]:
    """Parse ``V1,V2,...`` (finite numbers)."""
    values = []
    for part in text.split(","):
        try:
            values.append(finite_float(part.strip()))
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(
                f"--water-values needs comma-separated numbers, got {text!r}"
            ) from None
    return tuple(values)


def output_paths(chart: Path, output: Path | None) -> tuple[Path, Path]:
    """Where the grid and its preview go: ``charts/STEM.grid.npz`` under the cwd by default."""
    grid_path = output if output is not None else Path("charts") / f"{chart.stem}.grid.npz"
    name = grid_path.name
    stem = name[: -len(".npz")] if name.lower().endswith(".npz") else name
    return grid_path, grid_path.with_name(f"{stem}.png")


def summary_lines(chart: Path, result: IngestResult) -> list[str]:
    """The printed summary (grid size, cell size px and m, water fraction, regions)."""
    grid = result.grid
    if result.description:
        what = result.description
        cell = f"{result.cell_size_m:.3f} m square"
        if result.cell_px_x is not None and result.cell_px_y is not None:
            cell = f"{result.cell_px_x:.4g} x {result.cell_px_y:.4g} px, {cell}"
    elif result.image_size_px is None:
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
        *_depth_lines(grid),
        *(f"  {line}" for line in [current_line(grid)] if line is not None),
    ]


def _depth_lines(grid: Grid) -> list[str]:
    """The depth rule and its shallow cells, when the grid has one."""
    rule = grid.depth_rule
    if rule is None or grid.shallow is None:
        return []
    survey = next((s.name for s in grid.sources if s.role == "depth"), "survey")
    return [
        f"  depth           {survey}: draft {rule.draft_m:g} m + under-keel "
        f"{rule.under_keel_m:g} m, water under {rule.min_depth_m:g} m deep blocked "
        f"({int(grid.shallow.sum())} cells shallow only)",
    ]


def run(args: argparse.Namespace) -> int:
    """Ingest the chart, print the summary, write the grid and preview."""
    existing_input(args.chart)  # a mistyped path is answered before OpenCV and pyproj load
    from usvplan.chart.binarise import parse_colour
    from usvplan.chart.gis.sources import GisOptions
    from usvplan.chart.ingest import ingest_chart
    from usvplan.chart.preview import preview_png, render_preview
    from usvplan.chart.store import grid_to_bytes
    from usvplan.cli.progress import RowProgress

    water = [parse_colour(c) for c in args.water_colour] if args.water_colour else None
    land = [parse_colour(c) for c in args.land_colour] if args.land_colour else None
    current = current_spec(args)  # bad combinations are refused before the chart is read
    with RowProgress(enabled=not args.quiet) as rows:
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
            gis=GisOptions(
                layer=args.layer,
                polygons=args.polygons,
                water_values=args.water_values,
                depth=args.depth,
                draft_m=args.draft_m,
                under_keel_m=args.under_keel_m,
            ),
            current=current,
            progress=rows.update,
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
