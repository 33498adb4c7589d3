"""Dutch railway lines as RD (EPSG:28992) polylines through their real stations.

The station coordinates are WGS84 degrees, good to a few hundred metres (checked
against the Wikipedia coordinates of Rotterdam Centraal 51.9244 N 4.4694 E, Vlissingen
51.4442 N 3.5958 E, Vlissingen Souburg, Arnhem Centraal 51.9847 N 5.9008 E and
Hoek van Holland Strand/Haven), and are converted to RD (EPSG:28992) with pyproj;
between stations the track is taken straight, densified to 10 m.
The simulated train is placed on the polyline by its odometer distance.  A run longer
than the line reflects at the ends (the train shuttles back): a simplification for
benchmark runs of an hour on a 30 km line.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

__all__ = ["TRACKS", "Track", "get_track", "rd_to_wgs84"]

# (station, lat, lon) in travel order.
TRACKS: dict[str, tuple[tuple[str, float, float], ...]] = {
    "hoekselijn": (
        ("Rotterdam Centraal", 51.9249, 4.4690),
        ("Schiedam Centrum", 51.9215, 4.4093),
        ("Vlaardingen Oost", 51.9095, 4.3605),
        ("Vlaardingen Centrum", 51.9083, 4.3419),
        ("Vlaardingen West", 51.9034, 4.3240),
        ("Maassluis", 51.9166, 4.2555),
        ("Maassluis West", 51.9230, 4.2337),
        ("Hoek van Holland Haven", 51.9770, 4.1313),
    ),
    "zeeuwselijn": (
        ("Roosendaal", 51.5408, 4.4587),
        ("Bergen op Zoom", 51.4949, 4.2866),
        ("Rilland-Bath", 51.4282, 4.1636),
        ("Krabbendijke", 51.4290, 4.1163),
        ("Kruiningen-Yerseke", 51.4470, 4.0320),
        ("Kapelle-Biezelinge", 51.4754, 3.9680),
        ("Goes", 51.4988, 3.8907),
        ("Arnemuiden", 51.5017, 3.6788),
        ("Middelburg", 51.4955, 3.6167),
        ("Vlissingen Souburg", 51.4663, 3.5977),
        ("Vlissingen", 51.4437, 3.5965),
    ),
    "utrecht_arnhem": (
        ("Utrecht Centraal", 52.0894, 5.1101),
        ("Bunnik", 52.0666, 5.1995),
        ("Driebergen-Zeist", 52.0519, 5.2837),
        ("Maarn", 52.0640, 5.3713),
        ("Veenendaal-De Klomp", 52.0475, 5.5720),
        ("Ede-Wageningen", 52.0270, 5.6712),
        ("Wolfheze", 52.0005, 5.7918),
        ("Oosterbeek", 51.9934, 5.8464),
        ("Arnhem Centraal", 51.9850, 5.8989),
    ),
}

_SPACING_M = 10.0


@functools.lru_cache(maxsize=1)
def _to_rd():
    import pyproj

    return pyproj.Transformer.from_crs("EPSG:4326", "EPSG:28992", always_xy=True)


@functools.lru_cache(maxsize=1)
def _to_wgs():
    import pyproj

    return pyproj.Transformer.from_crs("EPSG:28992", "EPSG:4326", always_xy=True)


def rd_to_wgs84(x, y):
    """RD x, y [m] to (lat, lon) [degrees WGS84]."""
    lon, lat = _to_wgs().transform(np.asarray(x, float), np.asarray(y, float))
    return np.asarray(lat), np.asarray(lon)


@dataclass(frozen=True)
class Track:
    """A densified RD polyline with its cumulative length ``s`` [m]."""

    name: str
    stations: tuple[str, ...]
    station_rd: np.ndarray  # (n, 2) station RD x, y [m]
    x: np.ndarray
    y: np.ndarray
    s: np.ndarray

    @property
    def length_m(self) -> float:
        """Length of the line [m]."""
        return float(self.s[-1])

    def position(self, s_m):
        """RD x, y [m] at the arc length(s) ``s_m``, reflected into ``[0, length]``."""
        s = np.asarray(s_m, dtype=float)
        L = self.length_m
        s = np.mod(s, 2 * L)
        s = np.where(s > L, 2 * L - s, s)
        return np.interp(s, self.s, self.x), np.interp(s, self.s, self.y)

    def distance_to(self, x, y):
        """Shortest distance [m] of points to the polyline (vectorised over points)."""
        px = np.asarray(x, float)[:, None]
        py = np.asarray(y, float)[:, None]
        ax, ay = self.station_rd[:-1, 0], self.station_rd[:-1, 1]
        bx, by = self.station_rd[1:, 0], self.station_rd[1:, 1]
        dx, dy = bx - ax, by - ay
        u = np.clip(((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy), 0, 1)
        return np.min(np.hypot(px - (ax + u * dx), py - (ay + u * dy)), axis=1)


@functools.lru_cache(maxsize=None)
def get_track(name: str) -> Track:
    """Return the densified :class:`Track` of one of :data:`TRACKS`."""
    if name not in TRACKS:
        raise KeyError(f"Invalid track {name!r}. Allowed values are {sorted(TRACKS)}.")
    st = TRACKS[name]
    lon = np.array([p[2] for p in st])
    lat = np.array([p[1] for p in st])
    sx, sy = _to_rd().transform(lon, lat)
    seg = np.hypot(np.diff(sx), np.diff(sy))
    s_st = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(0.0, s_st[-1], _SPACING_M)
    s = np.append(s, s_st[-1])
    x = np.interp(s, s_st, sx)
    y = np.interp(s, s_st, sy)
    return Track(
        name=name,
        stations=tuple(p[0] for p in st),
        station_rd=np.column_stack([sx, sy]),
        x=x,
        y=y,
        s=s,
    )
