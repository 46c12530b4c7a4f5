"""GeoTIFF DEMs in and out (rasterio): heights in metres, pixel size from the geotransform.

A DEM file is one band of heights (a file of several bands needs the band named); its values
times the band's scale tag plus its offset tag are metres, and integer heights without those
tags need an explicit vertical scale. Pixels equal to the band's no-data value, or NaN, are
no-data (NaN in the array). The pixel size is the geotransform's, in metres (a file in a
geographic CRS, degrees per pixel, is refused); a file without one (rasterio reports the
identity transform) needs ``pixel_size`` from the caller. Pixels must be square and the
raster unrotated. Every defect is one :class:`TouchdownError` line.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from touchdown.errors import TouchdownError
from touchdown.files import atomic_write

Array = NDArray[np.float64]


def read_dem(
    path: str | os.PathLike[str],
    pixel_size: float | None = None,
    band: int | None = None,
    z_scale: float | None = None,
) -> tuple[Array, float]:
    """The DEM of ``path`` (metres, NaN = no data) and its pixel size (metres).

    A file of more than one band needs ``band`` (1-based): band 1 of an RGB image is not a
    height map. Heights are the band's values times its scale tag plus its offset tag
    (GDAL's convention), times ``z_scale`` if given; integer heights (a DEM in centimetres,
    an image) need one of the two, since an integer raster with neither is most likely not
    in metres.
    """
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning, RasterioIOError

    path = Path(path)
    if not path.is_file():
        raise TouchdownError(f"DEM file {path} does not exist")
    if z_scale is not None and not (np.isfinite(z_scale) and z_scale > 0):
        raise TouchdownError(f"--z-scale must be > 0 (metres per stored unit), got {z_scale:g}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NotGeoreferencedWarning)
            with rasterio.open(path) as src:
                count = src.count
                if count > 1 and band is None:
                    raise TouchdownError(
                        f"DEM file {path} has {count} bands ({', '.join(src.dtypes)}); a DEM is "
                        f"one band of heights: give --band N (1 … {count}) for the one that "
                        "holds them"
                    )
                index = 1 if band is None else int(band)
                if not 1 <= index <= count:
                    raise TouchdownError(
                        f"--band {index}: DEM file {path} has {count} band"
                        f"{'s' if count > 1 else ''} (1 … {count})"
                    )
                dtype = np.dtype(src.dtypes[index - 1])
                scale = float(src.scales[index - 1]) if src.scales else 1.0
                offset = float(src.offsets[index - 1]) if src.offsets else 0.0
                transform = src.transform
                nodata = src.nodatavals[index - 1] if src.nodatavals else src.nodata
                geographic = src.crs is not None and src.crs.is_geographic
                units = _linear_units(src.crs)
                georeferenced = not transform.is_identity
                raw = src.read(index, masked=False)
    except RasterioIOError:
        raise TouchdownError(f"DEM file {path} is not a raster rasterio can read") from None
    tagged = (scale, offset) != (1.0, 0.0)
    if not (np.isfinite(scale) and np.isfinite(offset)) or scale == 0:
        raise TouchdownError(f"DEM file {path} has a bad scale/offset tag ({scale:g}, {offset:g})")
    if dtype.kind in "iub" and not tagged and z_scale is None:
        raise TouchdownError(
            f"DEM file {path} holds integer heights ({dtype.name}) with no scale/offset tags: "
            "give --z-scale M, the metres per stored unit (e.g. 0.01 for centimetres), or "
            "convert it to float metres"
        )
    values = raw.astype(np.float64)
    missing = ~np.isfinite(values)
    if nodata is not None and not np.isnan(nodata):
        missing |= raw == nodata
    band_m = values * scale + offset
    if z_scale is not None:
        band_m = band_m * float(z_scale)
    band_m[missing] = np.nan
    if georeferenced and geographic:
        raise TouchdownError(
            f"DEM file {path} is in geographic coordinates (degrees per pixel); reproject it "
            "to a projected CRS in metres"
        )
    if georeferenced and not geographic and units is not None and units[1] != 1.0:
        raise TouchdownError(
            f"DEM file {path} is in a CRS whose unit is the {units[0]}, not the metre; "
            "reproject it to a projected CRS in metres (heights in metres too)"
        )
    if georeferenced:
        if pixel_size is not None:
            raise TouchdownError(
                f"DEM file {path} has a geotransform (pixel {abs(transform.a):g} m); "
                "--pixel-size is only for a file without one"
            )
        if transform.b != 0 or transform.d != 0:
            raise TouchdownError(f"DEM file {path} is rotated (geotransform has shear terms)")
        width, height = abs(transform.a), abs(transform.e)
        if not np.isclose(width, height, rtol=1e-6, atol=0.0):
            raise TouchdownError(
                f"DEM file {path} has non-square pixels ({width:g} m x {height:g} m)"
            )
        pixel = float(width)
    else:
        if pixel_size is None:
            raise TouchdownError(
                f"DEM file {path} has no pixel size (no geotransform); give --pixel-size"
            )
        pixel = float(pixel_size)
    if not np.isfinite(pixel) or pixel <= 0:
        raise TouchdownError(f"DEM file {path}: pixel size must be > 0, got {pixel:g}")
    band_m[~np.isfinite(band_m)] = np.nan
    if np.all(np.isnan(band_m)):
        raise TouchdownError(f"DEM file {path} holds no data (every pixel is no-data)")
    return band_m, pixel


def _linear_units(crs: object) -> tuple[str, float] | None:
    """(name, metres per unit) of a CRS's linear unit, or ``None`` when it does not say."""
    if crs is None:
        return None
    try:
        name, factor = crs.linear_units_factor  # type: ignore[attr-defined]
    except Exception:  # a CRS without a linear unit (geographic, or one rasterio cannot read)
        return None
    return str(name), float(factor)


def write_dem(path: str | os.PathLike[str], dem: Array, pixel: float) -> None:
    """Write ``dem`` (metres, NaN = no data) as a float32 GeoTIFF with square pixels of
    ``pixel`` metres (origin at (0, rows·pixel), north up), atomically.
    """
    import rasterio
    from rasterio.transform import from_origin

    dem = np.asarray(dem, dtype=np.float32)
    transform = from_origin(0.0, dem.shape[0] * pixel, pixel, pixel)

    def write(tmp: Path) -> None:
        with rasterio.open(
            tmp,
            "w",
            driver="GTiff",
            height=dem.shape[0],
            width=dem.shape[1],
            count=1,
            dtype="float32",
            transform=transform,
            nodata=np.nan,
        ) as dst:
            dst.write(dem, 1)

    atomic_write(Path(path), write)
