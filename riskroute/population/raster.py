"""Population rasters: CRS, units → people/m², true cell areas, windows, nodata, local pixel frames.

The risk engine needs the population density ρ [people/m²] at impact points given as local
east/north offsets [m] from each route sample (docs/model.md §3–§4). To stay exact and fast this
module never reprojects a raster. For each route sample it builds a *local frame*: the
fractional pixel position of the sample in the native grid and the 2×2 Jacobian
d[col, row]/d[east, north] [pixel/m] of the map east/north metres → pixel, a first-order Taylor
expansion of the CRS transform (exact to ~1e-5 relative over a few hundred metres). Impact
offsets are then mapped to pixels with one matrix product and the native cells are indexed
directly.

Gridded population comes in several flavours (docs/model.md §5): people per cell in EPSG:4326
(WorldPop, 3″), people per cell in Mollweide (GHS-POP, 100 m), or densities per km². People per
cell are divided by the cell's *true* area on the ellipsoid, which shrinks with latitude in a
geographic grid and differs from the nominal area by the areal scale factor in a projected one.
Nodata is never zero people unless the caller says so (``nodata="zero"``).

Pixel convention: fractional pixel coordinates are rasterio's continuous ones, ``(col, row) =
~transform @ (x, y)``; cell ``(r, c)`` covers ``c <= col < c + 1`` and ``r <= row < r + 1`` and its
centre is at ``(c + 0.5, r + 0.5)``.
"""

from __future__ import annotations

import functools
import math
from collections import OrderedDict
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pyproj
import rasterio
import rasterio.errors
from affine import Affine
from rasterio.enums import MaskFlags
from rasterio.windows import Window

from riskroute.digest import file_sha256
from riskroute.errors import InputError, ParameterError
from riskroute.formatting import format_lonlat
from riskroute.population.datasets import (
    PublishedDataset,
    declared_metadata,
    declared_units,
    recognise_dataset,
)
from riskroute.population.grid import RasterGrid
from riskroute.population.local_raster import open_raster_source
from riskroute.urls import RasterURL, is_url_text

__all__ = [
    "NODATA_POLICIES",
    "UNITS",
    "NodataPolicy",
    "PopulationRaster",
    "PopulationValueError",
    "Units",
    "declared_metadata",
    "declared_units",
]

Units = Literal["people_per_cell", "people_per_km2", "people_per_m2"]
NodataPolicy = Literal["error", "zero"]
UNITS: tuple[str, ...] = ("people_per_cell", "people_per_km2", "people_per_m2")
NODATA_POLICIES: tuple[str, ...] = ("error", "zero")

_WGS84 = pyproj.CRS.from_epsg(4326)


@functools.lru_cache(maxsize=32)
def _crs_and_transformers(
    wkt: str,
) -> tuple[pyproj.CRS, pyproj.Transformer, pyproj.Transformer]:
    """The CRS of a raster's WKT and its transformers lon/lat → CRS and back (``always_xy``).

    Made once per CRS and process: building the two transformers took about 1 ms of every
    raster opened, and a run opens its raster two to four times. pyproj's CRS and Transformer
    are thread-safe (pyproj 3.1+), so the threads of a fleet may share them. A WKT pyproj
    cannot read raises ``CRSError`` (not cached).
    """
    crs = pyproj.CRS.from_user_input(wkt)
    return (
        crs,
        pyproj.Transformer.from_crs(_WGS84, crs, always_xy=True),
        pyproj.Transformer.from_crs(crs, _WGS84, always_xy=True),
    )


#: densest plausible population [people/m²]: a packed standing crowd; more means wrong units
MAX_PLAUSIBLE_DENSITY_PER_M2 = 10.0

#: the library's advice for each argument of :meth:`PopulationRaster.open` that a
#: :class:`PopulationValueError` names
ARGUMENT_ADVICE = {
    "units": "check the units argument",
    "units_unknown": "give the units argument (people_per_cell, people_per_km2 or people_per_m2)",
    "nodata": "fill the raster, or open it with nodata='zero' if nodata really means nobody "
    "lives there",
}


class PopulationValueError(InputError):
    """Values of a population raster that an argument of :meth:`PopulationRaster.open` may explain.

    The file and the coordinate are where the values are; ``parameter`` (``"units"`` or
    ``"nodata"``; ``"units_unknown"`` when none was given) names the argument whose value may be
    the fix. The message is ``finding``
    followed by the library's advice for that argument (:data:`ARGUMENT_ADVICE`); a caller that
    knows where the argument came from rewrites the advice (riskroute.pipeline).

    Parameters
    ----------
    finding : str
        What is wrong, ending with the punctuation that precedes the advice.
    parameter : str
        ``"units"``, ``"units_unknown"`` (no units given and none found in the file) or
        ``"nodata"``.
    file : str or Path
        The raster file.
    where : str
        The coordinate (:func:`riskroute.formatting.format_lonlat`).
    """

    def __init__(self, finding: str, *, parameter: str, file: str | Path, where: str):
        self.finding = finding
        self.parameter = parameter
        super().__init__(f"{finding} {ARGUMENT_ADVICE[parameter]}", file=file, where=where)


class PopulationRaster(RasterGrid):
    """A population raster opened for windowed, unit-aware density lookups.

    Use :meth:`open`; the object is a context manager. Only metadata is read at open time (plus
    a one-block probe at each end of the file, so that a truncated file fails early); data are
    read window by window, so memory does not grow with the raster.

    Attributes
    ----------
    path : Path or RasterURL
        The raster file.
    crs : pyproj.CRS
        Its coordinate reference system.
    transform : affine.Affine
        Pixel → CRS coordinates (rasterio convention, may be rotated or south-up).
    width, height : int
        Raster size [cells].
    units : str
        ``"people_per_cell"``, ``"people_per_km2"`` or ``"people_per_m2"``.
    nodata_policy : str
        ``"error"`` (nodata → NaN) or ``"zero"`` (nodata → 0 people).
    band : int
        The band read (1-based).
    nodata_value : float or None
        The band's nodata value, if it has one.
    """

    def __init__(
        self, path: Path | RasterURL, dataset: Any, *, units: str, nodata_policy: str, band: int
    ):
        self.path = path
        self._dataset = dataset
        self.units = units
        self.nodata_policy = nodata_policy
        self.band = band
        self.width = int(dataset.width)
        self.height = int(dataset.height)
        self.transform: Affine = dataset.transform
        self._inverse: Affine = ~self.transform
        self.nodata_value: float | None = None if dataset.nodata is None else float(dataset.nodata)
        self._mask_flags = dataset.mask_flag_enums[band - 1]
        try:
            self.crs, self._to_crs, self._to_lonlat = _crs_and_transformers(dataset.crs.to_wkt())
        except pyproj.exceptions.CRSError as exc:
            raise InputError(
                f"its CRS cannot be understood ({exc}); assign a standard one with "
                "gdal_edit.py -a_srs EPSG:XXXX",
                file=path,
            ) from None
        self._is_geographic = bool(self.crs.is_geographic)
        self._geod = pyproj.Geod(ellps="WGS84")
        ellipsoid = self.crs.ellipsoid
        self._ellps_a = float(ellipsoid.semi_major_metre) if ellipsoid is not None else 6378137.0
        inv_f = float(ellipsoid.inverse_flattening) if ellipsoid is not None else 298.257223563
        self._ellps_f = 0.0 if inv_f == 0.0 else 1.0 / inv_f
        self._linear_unit_m = (
            1.0 if self._is_geographic else float(self.crs.axis_info[0].unit_conversion_factor)
        )
        self._area_cache: OrderedDict[tuple[int, int, int, int], np.ndarray] = OrderedDict()
        #: what the file says it holds (docs/model.md §9.4): ``units`` (one of :data:`UNITS`
        #: or None), ``units_text`` and ``units_where`` (the tag that said so), ``source``,
        #: ``year``, ``counts``, ``description`` (None where the file is silent)
        self.declared: dict[str, str | None] = declared_metadata(dataset, band)
        #: the published dataset the file's metadata name (WorldPop, GHS-POP, HRSL), or None
        self.dataset: PublishedDataset | None = None
        self._sha256: str | None = None
        self._resolution_m: tuple[float, float] | None = None
        self._step_m: float | None = None

    # ------------------------------------------------------------------ opening / closing
    @classmethod
    def open(
        cls, path: str | Path, *, units: str | None, nodata: str = "error", band: int = 1
    ) -> PopulationRaster:
        """Open a population raster.

        Parameters
        ----------
        path : str or Path
            A GeoTIFF (or any raster GDAL reads) with a CRS.
        units : {"people_per_cell", "people_per_km2", "people_per_m2"} or None
            What the cell values are. None: what the file says, from its ``units`` tags
            (:func:`declared_metadata`), else from the published dataset its name, tags and
            CRS are (WorldPop, GHS-POP, HRSL: :func:`~riskroute.population.datasets.
            recognise_dataset`); a file that says neither is refused.
        nodata : {"error", "zero"}
            What nodata means: ``"error"`` keeps it unknown (NaN in :meth:`read_density`),
            ``"zero"`` treats it as no people.
        band : int
            The band to read (1-based).

        Returns
        -------
        PopulationRaster

        Raises
        ------
        InputError
            Missing, unreadable, truncated or non-raster file; no CRS; a band the file lacks.
        ParameterError
            Unknown ``units`` or ``nodata``, a ``band`` that is not an integer.
        PopulationValueError
            ``units`` None and the file says nothing of its units; ``units`` that contradict
            the file's tags or the dataset it is.
        """
        path = RasterURL(str(path)) if is_url_text(str(path)) else Path(path)
        if units is not None and units not in UNITS:
            raise ParameterError(
                f"unknown population units {units!r}; use one of {', '.join(UNITS)}", "units"
            )
        if nodata not in NODATA_POLICIES:
            raise ParameterError(
                f"unknown nodata policy {nodata!r}; use 'error' or 'zero'", "nodata"
            )
        dataset = open_raster_source(path, what="population raster")
        try:
            cls._validate_dataset(path, dataset, band)
            raster = cls(path, dataset, units=units or "", nodata_policy=nodata, band=band)
            raster._settle_units(units)
            raster._probe()
        except BaseException:
            dataset.close()
            raise
        return raster

    def _settle_units(self, units: str | None) -> None:
        """The units of the values: given, or from the file's tags, or from the dataset it is;
        given units that contradict what the file says are refused."""
        path, band = self.path, self.band
        tags = {**self._dataset.tags(), **self._dataset.tags(band)}
        self.dataset = recognise_dataset(path.stem, tags, self.crs)
        declared = self.declared["units"]
        if units is None:
            if declared is None and self.dataset is None:
                raise PopulationValueError(
                    "the raster does not say what its values are: no units tag, and its name, "
                    "tags and CRS are not those of WorldPop, GHS-POP or HRSL as published;",
                    parameter="units_unknown",
                    file=path,
                    where=f"band {band}",
                )
            self.units = declared or self.dataset.units  # type: ignore[union-attr]
            return
        if declared is not None and declared != units:
            raise PopulationValueError(
                f"the raster declares its values as {declared} "
                f"({self.declared['units_where']} {self.declared['units_text']!r}), "
                f"not {units};",
                parameter="units",
                file=path,
                where=f"band {band}",
            )
        if declared is None and self.dataset is not None and self.dataset.units != units:
            raise PopulationValueError(
                f"the raster is {self.dataset.name} ({self.dataset.evidence}), published as "
                f"{self.dataset.units}, not {units};",
                parameter="units",
                file=path,
                where=f"band {band}",
            )

    @staticmethod
    def _validate_dataset(path: Path | RasterURL, dataset: Any, band: int) -> None:
        if not isinstance(band, (int, np.integer)) or isinstance(band, bool):
            raise ParameterError(f"band must be an integer, got {band!r}", "band")
        if not 1 <= band <= dataset.count:
            raise InputError(
                f"the raster has {dataset.count} band(s); choose a band from 1 to {dataset.count}",
                file=path,
                where=f"band {band}",
            )
        if dataset.crs is None or not dataset.crs.to_wkt():
            raise InputError(
                "the raster has no CRS; assign one with gdal_edit.py -a_srs EPSG:XXXX "
                "(e.g. EPSG:4326 for WorldPop, ESRI:54009 for GHS-POP)",
                file=path,
            )
        if dataset.width < 1 or dataset.height < 1:
            raise InputError("the raster is empty (0 cells)", file=path)
        kind = np.dtype(dataset.dtypes[band - 1]).kind
        if kind not in "uif":
            raise InputError(
                f"band data type {dataset.dtypes[band - 1]} is not a number type; "
                "population must be integer or floating point",
                file=path,
                where=f"band {band}",
            )
        if abs(dataset.transform.determinant) == 0.0 or not all(
            np.isfinite(list(dataset.transform)[:6])
        ):
            raise InputError(
                "the raster has no valid geotransform; georeference it (gdal_edit.py "
                "-a_ullr or -a_gt)",
                file=path,
            )

    def _probe(self) -> None:
        """Read the first and last block so that a truncated file fails at open."""
        block_h, block_w = self._dataset.block_shapes[self.band - 1]
        block_h, block_w = min(block_h, self.height), min(block_w, self.width)
        for window in (
            Window(0, 0, block_w, block_h),
            Window(self.width - block_w, self.height - block_h, block_w, block_h),
        ):
            self._read_raw(window)

    def _read_raw(self, window: Window) -> np.ndarray:
        try:
            return self._dataset.read(self.band, window=window, masked=False)
        except (rasterio.errors.RasterioError, OSError, ValueError) as exc:
            raise InputError(
                f"cannot read the raster data, the file may be truncated or corrupt "
                f"({_short(exc)}); download or regenerate it",
                file=self.path,
                where=f"band {self.band}",
            ) from None

    def close(self) -> None:
        """Close the underlying dataset."""
        self._dataset.close()

    def __enter__(self) -> PopulationRaster:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return (
            f"PopulationRaster({str(self.path)!r}, units={self.units!r}, "
            f"crs={self._crs_text()!r}, {self.width}x{self.height})"
        )

    def _crs_text(self) -> str:
        authority = self.crs.to_authority(min_confidence=90)
        return f"{authority[0]}:{authority[1]}" if authority else self.crs.to_wkt()

    def sha256(self) -> str | None:
        """SHA-256 of the file (hex), computed once in 1 MiB chunks; None for a raster read by
        URL (its identity is :meth:`remote_provenance`: the server's size and ETag)."""
        if isinstance(self.path, RasterURL):
            return None
        if self._sha256 is None:
            self._sha256 = file_sha256(self.path)
        return self._sha256

    def remote_provenance(self) -> dict[str, Any] | None:
        """For a raster read by URL: ``url``, ``size`` [bytes], ``etag``, ``last_modified``
        (:class:`~riskroute.population.remote.RemoteFile`); None for a local file."""
        remote = getattr(self._dataset, "remote", None)
        return None if remote is None else remote.provenance()

    def provenance(self) -> dict[str, Any]:
        """What the result was computed from, for summary.json.

        Returns
        -------
        dict
            ``file``, ``crs`` (authority string or WKT), ``resolution`` [CRS units, (x, y)],
            ``resolution_m`` [m, approx. at the centre], ``units``, ``nodata_policy``, ``band``,
            ``width``, ``height``, ``nodata_value``, ``sha256``, ``declared`` (what the file
            says it holds, :attr:`declared`), and, when its metadata name a published dataset,
            ``dataset`` (:attr:`dataset`).
        """
        return {
            "file": str(self.path),
            "crs": self._crs_text(),
            "resolution": list(self.resolution),
            "resolution_m": list(self.resolution_m),
            "units": self.units,
            "nodata_policy": self.nodata_policy,
            "band": self.band,
            "width": self.width,
            "height": self.height,
            # JSON has no NaN: a NaN nodata value (common in float rasters) is written "NaN"
            "nodata_value": (
                "NaN"
                if self.nodata_value is not None and math.isnan(self.nodata_value)
                else self.nodata_value
            ),
            "sha256": self.sha256(),
            "declared": dict(self.declared),
            **({} if self.dataset is None else {"dataset": self.dataset.as_dict()}),
            **({} if self.remote_provenance() is None else {"remote": self.remote_provenance()}),
        }

    # ------------------------------------------------------------------ data
    def read_density(self, window: Window) -> np.ndarray:
        """Population density of a window [people/m²].

        Parameters
        ----------
        window : rasterio.windows.Window
            Integer-aligned and inside the raster.

        Returns
        -------
        ndarray, shape (window.height, window.width), float64
            Density [people/m²]; NaN at nodata under policy ``"error"``, 0.0 under ``"zero"``.

        Raises
        ------
        ValueError
            The window is not inside the raster.
        InputError
            Unreadable data, or a negative or non-finite value that is not nodata.
        PopulationValueError
            (an ``InputError``) A density above :data:`MAX_PLAUSIBLE_DENSITY_PER_M2` (wrong
            ``units``).
        """
        col_off, row_off, width, height = self._check_window(window)
        if width == 0 or height == 0:
            return np.zeros((height, width), dtype=np.float64)
        raw = self._read_raw(window)
        values = raw.astype(np.float64)
        nodata = self._nodata_mask(raw, window)
        bad = ~nodata & ~(np.isfinite(values) & (values >= 0.0))
        if bad.any():
            r, c = np.argwhere(bad)[0]
            lon, lat = self.pixel_to_lonlat(
                np.array([col_off + c + 0.5]), np.array([row_off + r + 0.5])
            )
            raise InputError(
                f"population value {float(values[r, c])!r} in band {self.band} is negative or "
                "not finite and is not the nodata value; fix the raster or set its "
                "nodata value (gdal_edit.py -a_nodata)",
                file=self.path,
                where=format_lonlat(lon[0], lat[0]),
            )
        if self.units == "people_per_cell":
            values /= self.cell_area_window(window)
        elif self.units == "people_per_km2":
            values *= 1e-6
        values[nodata] = np.nan if self.nodata_policy == "error" else 0.0
        implausible = values > MAX_PLAUSIBLE_DENSITY_PER_M2
        if implausible.any():
            r, c = np.argwhere(implausible)[0]
            lon, lat = self.pixel_to_lonlat(
                np.array([col_off + c + 0.5]), np.array([row_off + r + 0.5])
            )
            raise PopulationValueError(
                f"population density {float(values[r, c]) * 1e6:.4g} people/km² (from the cell "
                f"value {float(raw[r, c]):.6g} read as {self.units}) is more than "
                f"{MAX_PLAUSIBLE_DENSITY_PER_M2:g} people per m², a packed crowd;",
                parameter="units",
                file=self.path,
                where=format_lonlat(lon[0], lat[0]),
            )
        return values

    def _nodata_mask(self, raw: np.ndarray, window: Window) -> np.ndarray:
        flags = set(self._mask_flags)
        if MaskFlags.nodata in flags and self.nodata_value is not None:
            if math.isnan(self.nodata_value):
                return np.isnan(raw)
            return raw == np.asarray(self.nodata_value).astype(raw.dtype)
        if flags == {MaskFlags.all_valid}:
            return np.zeros(raw.shape, dtype=bool)
        try:
            return self._dataset.read_masks(self.band, window=window) == 0
        except (rasterio.errors.RasterioError, OSError, ValueError) as exc:
            raise InputError(
                f"cannot read the raster's nodata mask ({_short(exc)})",
                file=self.path,
                where=f"band {self.band}",
            ) from None

    def density_at(self, lon: np.ndarray, lat: np.ndarray, *, block: int = 512) -> np.ndarray:
        """Population density at points, nearest cell [people/m²].

        Reads only the ``block`` × ``block`` tiles that hold points.

        Parameters
        ----------
        lon, lat : ndarray
            WGS84 longitude and latitude [deg].
        block : int
            Side of the tiles read [cells].

        Returns
        -------
        ndarray
            Density [people/m²], shape of ``lon``; NaN outside the raster, and at nodata under
            policy ``"error"`` (0.0 under ``"zero"``).
        """
        lon_arr = np.asarray(lon, dtype=np.float64)
        shape = np.broadcast_shapes(lon_arr.shape, np.shape(lat))
        cols, rows = self.lonlat_to_pixel(
            np.broadcast_to(lon_arr, shape).ravel(),
            np.broadcast_to(np.asarray(lat, dtype=np.float64), shape).ravel(),
        )
        result = np.full(cols.size, np.nan)
        inside = self.raster_contains_pixels(cols, rows)
        if not inside.any():
            return result.reshape(shape)
        index = np.flatnonzero(inside)
        col_idx = np.floor(cols[index]).astype(np.int64)
        row_idx = np.floor(rows[index]).astype(np.int64)
        tile_key = (row_idx // block) * (self.width // block + 1) + col_idx // block
        order = np.argsort(tile_key, kind="stable")
        _, starts = np.unique(tile_key[order], return_index=True)
        ends = np.append(starts[1:], order.size)
        for start, end in zip(starts, ends, strict=True):  # one iteration per tile, not per point
            members = order[start:end]
            tile_row, tile_col = row_idx[members[0]] // block, col_idx[members[0]] // block
            window = Window(
                tile_col * block,
                tile_row * block,
                min(block, self.width - tile_col * block),
                min(block, self.height - tile_row * block),
            )
            density = self.read_density(window)
            result[index[members]] = density[
                row_idx[members] - tile_row * block, col_idx[members] - tile_col * block
            ]
        return result.reshape(shape)


def _short(exc: BaseException) -> str:
    """An exception's text on one line, without GDAL's long paths repeated."""
    cause = exc.__cause__ or exc.__context__
    text = " ".join(str(exc).split())
    if cause is not None and "previous exception" in text:
        text = " ".join(str(cause).split())
    return text[:200] + ("…" if len(text) > 200 else "")
