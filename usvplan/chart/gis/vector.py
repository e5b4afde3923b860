"""Read water or land polygons from a GIS vector file (GeoPackage, Shapefile, GeoJSON, FlatGeobuf).

The layer is read with pyogrio (GDAL's OGR drivers) as WKB and turned into
shapely geometries in the layer's own CRS. Only polygonal parts count:
polygons, multipolygons and the polygons inside geometry collections; points
and lines are skipped (a river's centre line has no area). Invalid geometries
(a bow-tie ring, a self-touching hole) are repaired with
:func:`shapely.make_valid` and a warning names the feature and GEOS's reason; a
feature whose repair leaves no area is refused by name.

What the polygons are (``--polygons water|land``) defaults to water when the
layer or file name says water, river, lake (and similar words); otherwise the
user is asked to say.
"""

from __future__ import annotations

import importlib
import logging
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from usvplan.errors import InputFileError, ParameterError

log = logging.getLogger(__name__)

PolygonKind = Literal["water", "land"]

#: File suffixes read as vector layers (``.json`` only when the file is GeoJSON).
VECTOR_SUFFIXES: tuple[str, ...] = (".gpkg", ".shp", ".geojson", ".fgb", ".json")
#: Words in a layer or file name that say its polygons are water.
WATER_WORDS: tuple[str, ...] = (
    "water", "river", "lake", "reservoir", "canal", "stream", "estuary", "lagoon", "harbour",
    "harbor", "sea", "bay", "hydro",
)
_GEOJSON_TYPES = re.compile(
    rb'"type"\s*:\s*"(FeatureCollection|Feature|Polygon|MultiPolygon|GeometryCollection)"'
)
_GIS_EXTRA = "reinstall usvplan (pip install usvplan) to get pyogrio, shapely and rasterio"


@dataclass(frozen=True, slots=True)
class PolygonLayer:
    """The polygons of one layer, merged, in the layer's CRS.

    Attributes
    ----------
    geometry : shapely geometry
        The union of all polygonal parts (a Polygon or MultiPolygon), valid.
    crs : str
        The layer's CRS (``"EPSG:NNNN"`` or WKT).
    layer : str
        The layer's name.
    kind : {"water", "land"}
        What the polygons are.
    features : int
        Features with area read (after repair).
    repaired : int
        Features that were invalid and repaired.
    """

    geometry: Any
    crs: str
    layer: str
    kind: PolygonKind
    features: int
    repaired: int


def gis_module(name: str) -> Any:
    """Import a GIS library lazily, or say how to get it (one line).

    Raises
    ------
    ParameterError
        When the library is not installed.
    """
    try:
        return importlib.import_module(name)
    except ImportError:
        package = name.split(".")[0]
        raise ParameterError(f"GIS charts need the {package} package: {_GIS_EXTRA}") from None


def is_vector_path(path: Path) -> bool:
    """Whether ``path`` names a vector source (``.json`` only when it holds GeoJSON)."""
    suffix = path.suffix.lower()
    if suffix not in VECTOR_SUFFIXES:
        return False
    if suffix != ".json":
        return True
    try:
        with path.open("rb") as handle:
            head = handle.read(4096)
    except OSError:
        return False
    return bool(_GEOJSON_TYPES.search(head))


def read_polygons(path: Path, *, layer: str | None, kind: PolygonKind | None) -> PolygonLayer:
    """Read and merge the polygons of a vector file's layer.

    Parameters
    ----------
    path : Path
        The vector file.
    layer : str, optional
        Layer name; without it the file's only polygon layer.
    kind : {"water", "land"}, optional
        What the polygons are; without it, water when the name says so.

    Raises
    ------
    InputFileError
        Unreadable file, missing or empty layer, no CRS, a feature that cannot be repaired.
    ParameterError
        Several polygon layers and no ``layer``, or no ``kind`` and a name that does not say.
    """
    pyogrio = gis_module("pyogrio")
    shapely = gis_module("shapely")
    name = _pick_layer(path, layer, pyogrio)
    try:
        meta, _, wkb, _ = pyogrio.raw.read(path, layer=name, read_geometry=True, columns=[])
    except Exception as exc:  # noqa: BLE001 - GDAL raises DataSourceError, DataLayerError, ...
        raise InputFileError(path, f"cannot read layer {name!r} ({_first_line(exc)})") from None
    crs = meta.get("crs")
    if not crs:
        raise InputFileError(
            path, f"layer {name!r} has no CRS (unknown CRS); add a .prj or set it in the file"
        )
    if wkb is None or len(wkb) == 0:
        raise InputFileError(path, f"layer {name!r} is empty (no features)")
    parts, repaired = _polygonal_parts(path, name, wkb, shapely)
    if not parts:
        raise InputFileError(
            path, f"layer {name!r} has no polygons ({len(wkb)} features, none with area)"
        )
    geometry = shapely.union_all(parts)
    return PolygonLayer(
        geometry=geometry,
        crs=str(crs),
        layer=name,
        kind=kind if kind is not None else _kind_from_names(path, name),
        features=len(parts),
        repaired=repaired,
    )


def _pick_layer(path: Path, layer: str | None, pyogrio: Any) -> str:
    """The layer to read: ``layer`` if it exists, else the only polygon layer."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            layers = [(str(n), str(t)) for n, t in pyogrio.list_layers(path)]
    except Exception as exc:  # noqa: BLE001 - a damaged file raises several GDAL errors
        raise InputFileError(path, f"not a readable vector file ({_first_line(exc)})") from None
    names = [n for n, _ in layers]
    if not names:
        raise InputFileError(path, "the file has no layers")
    if layer is not None:
        if layer not in names:
            raise InputFileError(
                path, f"no layer {layer!r}; the layers are {', '.join(names)}"
            )
        return layer
    if len(names) == 1:
        return names[0]
    polygonal = [n for n, t in layers if "polygon" in t.lower() or t.lower() == "unknown"]
    if len(polygonal) == 1:
        return polygonal[0]
    raise ParameterError(
        f"{path}: {len(names)} layers ({', '.join(names)}); pick one with --layer NAME"
    )


def _polygonal_parts(path: Path, layer: str, wkb: Any, shapely: Any) -> tuple[list[Any], int]:
    """Valid polygonal parts of every feature, and how many features needed repair."""
    parts: list[Any] = []
    repaired = 0
    for index, blob in enumerate(wkb):
        if blob is None:
            continue
        try:
            geom = shapely.from_wkb(blob)
        except Exception as exc:  # noqa: BLE001 - GEOSException on malformed WKB
            raise InputFileError(
                path, f"layer {layer!r} feature {index}: unreadable geometry ({exc})"
            ) from None
        area = _polygonal(geom, shapely)
        if area is None:
            continue  # points and lines carry no water area
        if not shapely.is_valid(area):
            reason = shapely.is_valid_reason(area)
            area = _polygonal(shapely.make_valid(area), shapely)
            if area is None or area.is_empty or area.area <= 0:
                raise InputFileError(
                    path, f"layer {layer!r} feature {index}: invalid polygon ({reason}) that "
                    "cannot be repaired; fix or delete it",
                )
            repaired += 1
            log.warning(
                "%s: layer %r feature %d: invalid polygon (%s) repaired", path, layer, index, reason
            )
        if not area.is_empty and area.area > 0:
            parts.append(area)
    return parts, repaired


def _polygonal(geom: Any, shapely: Any) -> Any:
    """The polygons of ``geom`` as one geometry (a collection's polygons), or None."""
    kind = geom.geom_type
    if kind in ("Polygon", "MultiPolygon"):
        return geom
    if kind == "GeometryCollection":
        polys = [g for g in geom.geoms if g.geom_type in ("Polygon", "MultiPolygon")]
        return shapely.union_all(polys) if polys else None
    return None


def _kind_from_names(path: Path, layer: str) -> PolygonKind:
    """Water when the layer or file name says so, else a ParameterError asking."""
    for text in (layer, path.stem):
        lowered = text.lower()
        if any(word in lowered for word in WATER_WORDS):
            return "water"
    raise ParameterError(
        f"{path}: are the polygons of layer {layer!r} water or land? The name does not say; "
        "give --polygons water or --polygons land"
    )


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
