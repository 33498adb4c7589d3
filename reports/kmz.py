"""``OUT/campaign.kmz``: the campaign for Google Earth (thesis 5.4.6.4, Fig. 5.22).

Layout of the KMZ (a zip file; ``doc.kml`` first, as Google Earth expects)::

    doc.kml
    files/<night>/<run>/<seq>.jpg      the curve pictures, packed (JPEG, 640 px wide)

``doc.kml`` (OGC KML 2.2) holds a Folder per night, in it a Folder per run, in it:

* a Folder per friction class (``high``, ``medium``, ``low``) with one Placemark per
  valid, located curve at its start position: icon coloured by class, ``TimeStamp``
  at ``start_utc`` (Google Earth's time slider), a balloon with the curve picture
  and the key values, and the same values as ``ExtendedData`` (GIS tools read them
  as attribute fields);
* ``track``: the measured track from the accepted GPS fixes (one a second), a thin
  grey line for the whole run and, over it, one thick line per valid curve coloured
  by its class (red low, orange medium, green high: friction along the track);
* ``invalid curves`` (hidden): a grey Placemark per located invalid curve with the
  reject reasons in its name's balloon.

Everything is built from the classifier table and the run signals; nothing is
computed here.  The file is byte-identical for the same inputs (fixed element order,
fixed zip time stamps).
"""

from __future__ import annotations

import html
import math
import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path
from urllib.parse import quote

import cv2
import numpy as np
import pandas as pd

from .style import KML_CLASS_COLOURS as CLASS_COLOURS
from ..atomic import atomic_path
from ..pipeline.stats import valid_mask

__all__ = ["CLASS_COLOURS", "build_kml_document", "picture_member", "write_kmz"]

KML_NS = "http://www.opengis.net/kml/2.2"
#: KML colours (aabbggrr) per friction class; grey for invalid curves.
INVALID_COLOUR = "ff909090"
CLASS_ORDER = ("high", "medium", "low")
_ICON = "http://maps.google.com/mapfiles/kml/shapes/placemark_circle.png"
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
#: Width [px] of the pictures packed into the KMZ.
PICTURE_WIDTH = 640

# (column, label, format) of the balloon and ExtendedData
_KEY_VALUES = (
    ("start_utc", "start (UTC)", None),
    ("friction_class", "class", None),
    ("cof_half_slip", "COF at half max slip", "{:.3f}"),
    ("slip_max_pct", "max slip [%]", "{:.2f}"),
    ("train_speed_kmh", "train speed [km/h]", "{:.1f}"),
    ("distance_m", "distance [m]", "{:.1f}"),
    ("duration_s", "duration [s]", "{:.2f}"),
    ("lat", "latitude [deg]", "{:.7f}"),
    ("lon", "longitude [deg]", "{:.7f}"),
    ("frame1_start", "camera 1 start frame", "{:.0f}"),
    ("frame1_stop", "camera 1 stop frame", "{:.0f}"),
    ("frame2_start", "camera 2 start frame", "{:.0f}"),
    ("frame2_stop", "camera 2 stop frame", "{:.0f}"),
    ("frame3_start", "camera 3 start frame", "{:.0f}"),
    ("frame3_stop", "camera 3 stop frame", "{:.0f}"),
    ("cof_max", "f max", "{:.3f}"),
    ("slip_at_cof_max", "slip at f max [%]", "{:.2f}"),
    ("cof_09max", "0.9 f max", "{:.3f}"),
    ("slip_at_cof_09max", "slip at 0.9 f max [%]", "{:.2f}"),
    ("cof_15", "f at 15 % slip", "{:.3f}"),
    ("initial_slope", "initial slope [1/%]", "{:.3f}"),
    ("fit_a", "Eq. 5.2 a", "{:.4f}"),
    ("fit_b", "Eq. 5.2 b", "{:.4f}"),
    ("fit_c", "Eq. 5.2 c", "{:.4f}"),
    ("reject_reason", "reject reason", None),
)


def _val(v, fmt) -> str:
    if v is None:
        return ""
    if isinstance(v, float) and math.isnan(v):
        return ""
    if fmt is None:
        return str(v)
    try:
        return fmt.format(float(v))
    except (TypeError, ValueError):
        return str(v)


def _sub(parent, tag, text=None, **attrib):
    el = ET.SubElement(parent, f"{{{KML_NS}}}{tag}", attrib)
    if text is not None:
        el.text = text
    return el


def one_per_second(utc_ns: np.ndarray) -> np.ndarray:
    """Mask keeping the first fix of each UTC second (and the last fix).

    The same thinning as the stored run records (``trispec.pipeline.batch``), and
    idempotent, so a KMZ made from fresh runs equals one made from stored records.
    """
    t = np.asarray(utc_ns, dtype=np.int64)
    if len(t) == 0:
        return np.zeros(0, bool)
    keep = np.concatenate([[True], np.diff(t // 1_000_000_000) > 0])
    return keep


def picture_member(night: str, run: str, seq: int) -> str:
    """Name of a curve picture inside the KMZ."""
    return f"files/{night}/{run}/{int(seq):04d}.jpg"


def _style(doc, sid, colour, icon_scale=0.9, line_width=None):
    st = _sub(doc, "Style", id=sid)
    ic = _sub(st, "IconStyle")
    _sub(ic, "color", colour)
    _sub(ic, "scale", f"{icon_scale}")
    _sub(_sub(ic, "Icon"), "href", _ICON)
    if line_width is not None:
        ls = _sub(st, "LineStyle")
        _sub(ls, "color", colour)
        _sub(ls, "width", f"{line_width}")
    return st


def _coords(lon, lat) -> str:
    return " ".join(f"{x:.7f},{y:.7f},0" for x, y in zip(lon, lat, strict=True))


def _href(path: str) -> str:
    """A relative link as balloon HTML takes it: percent-encoded, then HTML-escaped."""
    return html.escape(quote(path, safe="/."), quote=True)


def _balloon(row, picture: str | None) -> str:
    """The balloon HTML of a curve; every text from the data is escaped (a night or run
    name is text, never markup), every link percent-encoded.
    """
    cells = []
    for col, label, fmt in _KEY_VALUES:
        text = _val(getattr(row, col, None), fmt)
        if text:
            cells.append(f"<tr><td>{label}</td><td><b>{html.escape(text)}</b></td></tr>")
    img = f'<img src="{_href(picture)}" width="{PICTURE_WIDTH}"/><br/>' if picture else ""
    clip = f"{row.night}/{row.run}/clips/{int(row.seq):04d}.avi"
    return (f"{img}<table>{''.join(cells)}</table>"
            f'<a href="{_href(clip)}">camera-1 clip</a> (next to the KMZ)')


def _extended(pm, row):
    ext = _sub(pm, "ExtendedData")
    for col in ("curve_id",) + tuple(c for c, _, _ in _KEY_VALUES):
        d = _sub(ext, "Data", name=col)
        _sub(d, "value", _val(getattr(row, col, None), None if col in ("curve_id",) else
                              dict((c, f) for c, _, f in _KEY_VALUES).get(col)))


def build_kml_document(classifier: pd.DataFrame, tracks=None, pictures=frozenset()) -> bytes:
    """Build the ``doc.kml`` of the KMZ (UTF-8 bytes).

    Parameters
    ----------
    classifier : pandas.DataFrame
        The classifier table (contract B.1) with ``seq``.
    tracks : dict, optional
        ``(night, run) -> {"utc_ns", "lat", "lon"}`` arrays of the accepted GPS fixes
        (``RunResult.signals["gps"]``).
    pictures : set of str
        Curve ids whose picture is packed (:func:`picture_member`).
    """
    tracks = tracks or {}
    ET.register_namespace("", KML_NS)
    kml = ET.Element(f"{{{KML_NS}}}kml")
    doc = _sub(kml, "Document")
    _sub(doc, "name", "TriSpec traction curves")
    _sub(doc, "open", "1")
    for cls in CLASS_ORDER:
        _style(doc, f"curve_{cls}", CLASS_COLOURS[cls], line_width=6)
    _style(doc, "curve_invalid", INVALID_COLOUR, icon_scale=0.6, line_width=2)
    df = classifier.copy()
    df["_valid"] = valid_mask(df)
    df["_located"] = df["lat"].notna() & df["lon"].notna()
    runs = sorted({(str(n), str(r)) for n, r in zip(df["night"], df["run"], strict=True)}
                  | {(str(n), str(r)) for n, r in tracks})
    nights = {}
    for night, run in runs:
        if night not in nights:
            nf = _sub(doc, "Folder")
            _sub(nf, "name", night)
            nights[night] = nf
        rf = _sub(nights[night], "Folder")
        _sub(rf, "name", run)
        sub = df[(df["night"].astype(str) == night) & (df["run"].astype(str) == run)]
        sub = sub.sort_values("seq", kind="stable")
        ok = sub[sub["_valid"] & sub["_located"]]
        for cls in CLASS_ORDER:
            members = ok[ok["friction_class"] == cls]
            if members.empty:
                continue
            cf = _sub(rf, "Folder")
            _sub(cf, "name", cls)
            for row in members.itertuples(index=False):
                pic = picture_member(night, run, row.seq) if row.curve_id in pictures else None
                pm = _sub(cf, "Placemark", id=f"c_{night}_{run}_{int(row.seq):04d}")
                _sub(pm, "name", row.curve_id)
                _sub(pm, "description", _balloon(row, pic))
                _sub(_sub(pm, "TimeStamp"), "when", str(row.start_utc))
                _sub(pm, "styleUrl", f"#curve_{cls}")
                _extended(pm, row)
                _sub(_sub(pm, "Point"), "coordinates", _coords([row.lon], [row.lat]))
        trk = tracks.get((night, run))
        if trk is not None and len(trk["lat"]) >= 2:
            tf = _sub(rf, "Folder")
            _sub(tf, "name", "track")
            t, lat, lon = (np.asarray(trk[k]) for k in ("utc_ns", "lat", "lon"))
            keep = one_per_second(t)
            t, lat, lon = t[keep], lat[keep], lon[keep]
            pm = _sub(tf, "Placemark")
            _sub(pm, "name", "measured track")
            _sub(pm, "styleUrl", "#curve_invalid")
            ls = _sub(pm, "LineString")
            _sub(ls, "tessellate", "1")
            _sub(ls, "coordinates", _coords(lon, lat))
            for row in ok.itertuples(index=False):
                t0 = pd.Timestamp(row.start_utc).value
                t1 = pd.Timestamp(row.stop_utc).value
                a, b = np.searchsorted(t, [t0, t1], side="left")
                sel = slice(max(a - 1, 0), min(b + 1, len(t)))
                if sel.stop - sel.start < 2:
                    continue
                pm = _sub(tf, "Placemark")
                _sub(pm, "name", f"{row.curve_id} ({row.friction_class})")
                span = _sub(pm, "TimeSpan")  # KML 2.2 order: TimePrimitive before styleUrl
                _sub(span, "begin", str(row.start_utc))
                _sub(span, "end", str(row.stop_utc))
                _sub(pm, "styleUrl", f"#curve_{row.friction_class}"
                     if row.friction_class in CLASS_COLOURS else "#curve_invalid")
                ls = _sub(pm, "LineString")
                _sub(ls, "tessellate", "1")
                _sub(ls, "coordinates", _coords(lon[sel], lat[sel]))
        bad = sub[~sub["_valid"] & sub["_located"]]
        if not bad.empty:
            bf = _sub(rf, "Folder")
            _sub(bf, "name", "invalid curves")
            _sub(bf, "visibility", "0")
            for row in bad.itertuples(index=False):
                pm = _sub(bf, "Placemark", id=f"x_{night}_{run}_{int(row.seq):04d}")
                _sub(pm, "name", row.curve_id)
                _sub(pm, "visibility", "0")
                _sub(pm, "description", f"invalid: {html.escape(str(row.reject_reason))}<br/>"
                     + _balloon(row, None))
                _sub(_sub(pm, "TimeStamp"), "when", str(row.start_utc))
                _sub(pm, "styleUrl", "#curve_invalid")
                _extended(pm, row)
                _sub(_sub(pm, "Point"), "coordinates", _coords([row.lon], [row.lat]))
    ET.indent(kml, space=" ")
    return ET.tostring(kml, encoding="utf-8", xml_declaration=True) + b"\n"


def _jpeg(png_path: Path) -> bytes | None:
    img = cv2.imread(str(png_path), cv2.IMREAD_COLOR)
    if img is None:
        return None
    h, w = img.shape[:2]
    if w > PICTURE_WIDTH:
        img = cv2.resize(img, (PICTURE_WIDTH, int(round(h * PICTURE_WIDTH / w))),
                         interpolation=cv2.INTER_AREA)
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 85])
    return buf.tobytes() if ok else None


def write_kmz(path, classifier: pd.DataFrame, tracks=None, picture_dir=None) -> Path:
    """Write ``campaign.kmz`` atomically.

    Parameters
    ----------
    path : path-like
        The KMZ file.
    classifier : pandas.DataFrame
        The campaign's classifier table.
    tracks : dict, optional
        See :func:`build_kml_document`.
    picture_dir : path-like, optional
        The output folder holding ``<night>/<run>/curves/<seq>.png``; the pictures
        of valid, located curves found there are packed (none when ``None``, e.g.
        ``run --skip pictures``).
    """
    members = {}
    if picture_dir is not None:
        valid = classifier[valid_mask(classifier) & classifier["lat"].notna().to_numpy()]
        for row in valid.itertuples(index=False):
            png = Path(picture_dir) / str(row.night) / str(row.run) / "curves" / \
                f"{int(row.seq):04d}.png"
            if png.is_file():
                data = _jpeg(png)
                if data is not None:
                    members[row.curve_id] = (picture_member(row.night, row.run, row.seq), data)
    doc = build_kml_document(classifier, tracks, frozenset(members))
    path = Path(path)
    with atomic_path(path) as tmp:
        with zipfile.ZipFile(tmp, "w") as zf:
            info = zipfile.ZipInfo("doc.kml", _ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, doc)
            for _, (name, data) in sorted(members.items()):
                info = zipfile.ZipInfo(name, _ZIP_TIME)
                info.compress_type = zipfile.ZIP_STORED  # JPEG does not deflate
                zf.writestr(info, data)
    return path
