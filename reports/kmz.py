"""``OUT/campaign.kmz`` and ``OUT/campaign.kml``: the campaign for Google Earth and GIS
tools (thesis 5.4.6.4, Fig. 5.22).

Both files hold the same document, built here by :func:`build_kml_document`; only the
links differ (Google's KMZ rules: a relative link inside a KMZ resolves inside the
archive, so a file next to the KMZ is reached with ``../``):

=================  ===============================  =================================
link               in ``campaign.kmz``              in ``campaign.kml``
=================  ===============================  =================================
curve picture      ``files/<night>/<run>/<seq>.jpg``  ``<night>/<run>/curves/<seq>.png``
                   (packed, JPEG 640 px wide)
clip, curve TSV    ``../<night>/<run>/clips/...``   ``<night>/<run>/clips/...``
icon, legend       ``files/circle.png``,            ``campaign.kmz/files/...`` (Google
                   ``files/legend.png`` (packed)    Earth reads files inside a KMZ)
=================  ===============================  =================================

A link is written only when its file exists (``picture_path``, ``tsv_path``,
``clip_path`` of :func:`trispec.reports.classifier.with_output_paths`): with ``--skip
clips`` or for a run without video no balloon names a clip.  No link leaves the
machine: icons and legend are packed in the KMZ (works offline).

Two documents (OGC KML 2.2, validated against the schema in the tests).  Output
contract B asks for "one Placemark per valid curve at its start position": the main
document (``campaign.kml``, the KMZ's ``doc.kml``) holds exactly those and nothing
else, so that a tool or a script counting its Placemarks finds the valid curves; the
tracks, the rejected cycles and the other stages' layers are in the layers document
(``campaign_layers.kml`` beside the KML, ``layers.kml`` inside the KMZ), which the
main document links (Google Earth shows it in the same tree, under "more layers")::

    Document            name, Snippet, description (legend: classes and COF limits),
                        LookAt over all curves, styles
      ScreenOverlay     the legend picture, bottom left
      Folder <night>    LookAt
        Folder <run>    description (track, direction, counts), LookAt
          Document "<class> - <night>/<run>"    a Placemark per valid, located curve
                                                 (and the typed Schema "curve")
      Folder "more layers"
        NetworkLink                             -> the layers document

    Document            (layers) name, Snippet, LookAt, styles
      Folder <night>
        Folder <run>
          Folder "track - <night>/<run>"        the GPS track, one coloured line per curve
          Document "rejected - <night>/<run>"   (hidden) a grey Placemark per located
                                                 invalid curve, its reasons in words
      Folder <extra layer>                      :class:`KmlLayer` of other engineers

The NetworkLink sits in a Folder, not at the top of the document: GDAL's LIBKML driver
(QGIS) reads a KMZ whose document has a top-level NetworkLink as one of its own
multi-layer KMZs, only the linked files, and would lose the curves.  GDAL reads the
main document's curves from either file, and the layers document on its own.  A
campaign with no track, no located rejected cycle and no extra layer has no layers
document and no link.

Folder names are unique (a GIS tool makes a layer of each: ``high - 2008-10-14_x/231507``,
not ``high (#2)``).  Placemark labels are the short cycle number (``12``), shown on
hover only (a StyleMap with a hidden normal label), so labels along a line do not
overlap; the curve id is the balloon title's first row and a typed field.  Every
Placemark has a Snippet (class, COF, speed or the reason), a TimeStamp (Google Earth's
time slider) and ``ExtendedData/SchemaData`` against the Schema ``curve`` (one per
class container, see :func:`_curve_container`) whose
``SimpleField`` types (``double``, ``int``, ``bool``, ``string``) make GDAL's LIBKML
driver (QGIS) read numbers as numbers.

Everything is built from the classifier table and the run signals; nothing is
computed here.  The files are byte-identical for the same inputs (fixed element order,
fixed zip time stamps, ids from a hash of the curve id).
"""

from __future__ import annotations

import dataclasses
import hashlib
import html
import math
import re
import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path
from urllib.parse import quote

import cv2
import numpy as np
import pandas as pd

from .style import CLASS_COLOURS as RGB_COLOURS
from .style import KML_CLASS_COLOURS as CLASS_COLOURS
from ..atomic import atomic_path, atomic_write_bytes
from ..pipeline.reasons import REASONS
from ..pipeline.stats import HIGH_LIMIT, LOW_LIMIT, valid_mask

__all__ = ["CLASS_COLOURS", "KmlLayer", "KmlLine", "KmlPoint", "build_kml_document",
           "build_kml_documents", "picture_member", "write_kml_and_kmz", "write_kml_file",
           "write_kmz"]

KML_NS = "http://www.opengis.net/kml/2.2"
#: KML colours (aabbggrr) per friction class; grey for invalid curves.
INVALID_COLOUR = "ff909090"
CLASS_ORDER = ("high", "medium", "low")
ICON_MEMBER = "files/circle.png"
LEGEND_MEMBER = "files/legend.png"
#: The layers document (tracks, rejected cycles, extra layers): its member in the KMZ
#: (beside ``doc.kml``, so its relative links resolve as those of ``doc.kml``) and, for
#: ``campaign.kml``, the file beside it.
LAYERS_MEMBER = "layers.kml"
LAYERS_KML = "campaign_layers.kml"
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
#: Width [px] of the pictures packed into the KMZ.
PICTURE_WIDTH = 640

# (column, label, format, KML type) of the balloon and the typed fields
_KEY_VALUES = (
    ("curve_id", "curve", None, "string"),
    ("start_utc", "start (UTC)", None, "string"),
    ("friction_class", "class", None, "string"),
    ("measured_class", "class of its COF", None, "string"),
    ("cof_half_slip", "COF at half max slip [-]", "{:.3f}", "double"),
    ("slip_max_pct", "max slip [%]", "{:.2f}", "double"),
    ("train_speed_kmh", "train speed [km/h]", "{:.1f}", "double"),
    ("normal_force_n", "normal force [N]", "{:.0f}", "double"),
    ("track", "track", None, "string"),
    ("direction", "direction", None, "string"),
    ("position_source", "position source", None, "string"),
    ("distance_m", "distance [m]", "{:.1f}", "double"),
    ("duration_s", "duration [s]", "{:.2f}", "double"),
    ("lat", "latitude [deg]", "{:.7f}", "double"),
    ("lon", "longitude [deg]", "{:.7f}", "double"),
    ("frame1_start", "camera 1 start frame", "{:.0f}", "int"),
    ("frame1_stop", "camera 1 stop frame", "{:.0f}", "int"),
    ("frame2_start", "camera 2 start frame", "{:.0f}", "int"),
    ("frame2_stop", "camera 2 stop frame", "{:.0f}", "int"),
    ("frame3_start", "camera 3 start frame", "{:.0f}", "int"),
    ("frame3_stop", "camera 3 stop frame", "{:.0f}", "int"),
    ("cof_max", "f max [-]", "{:.3f}", "double"),
    ("slip_at_cof_max", "slip at f max [%]", "{:.2f}", "double"),
    ("cof_09max", "0.9 f max [-]", "{:.3f}", "double"),
    ("slip_at_cof_09max", "slip at 0.9 f max [%]", "{:.2f}", "double"),
    ("cof_15", "f at 15 % slip [-]", "{:.3f}", "double"),
    ("initial_slope", "initial slope [1/%]", "{:.3f}", "double"),
    ("fit_a", "Eq. 5.2 a", "{:.4f}", "double"),
    ("fit_b", "Eq. 5.2 b", "{:.4f}", "double"),
    ("fit_c", "Eq. 5.2 c", "{:.4f}", "double"),
    ("reject_reason", "reject reason", None, "string"),
)
#: Fields of the Schema ``curve`` beyond the balloon values.
_EXTRA_FIELDS = (("night", "string"), ("run", "string"), ("seq", "int"), ("valid", "bool"),
                 ("picture_path", "string"), ("tsv_path", "string"), ("clip_path", "string"))


# ------------------------------------------------------------------ extension layers
@dataclasses.dataclass(frozen=True)
class KmlPoint:
    """A placemark of an extra layer: position [deg], texts, optional time and data."""

    name: str
    lon: float
    lat: float
    description: str = ""
    snippet: str = ""
    when: str | None = None
    colour: str = "ff0000ff"  # aabbggrr
    data: tuple = ()           # ((name, text), ...) as untyped ExtendedData


@dataclasses.dataclass(frozen=True)
class KmlLine:
    """A line of an extra layer: ``lon``/``lat`` sequences [deg], colour aabbggrr."""

    name: str
    lon: tuple
    lat: tuple
    colour: str = "ff0000ff"
    width: float = 4.0
    description: str = ""
    begin: str | None = None
    end: str | None = None


@dataclasses.dataclass(frozen=True)
class KmlLayer:
    """An extra top-level folder of the KMZ/KML (``write_kmz(..., extra_layers=...)``).

    Plain data, so other stages (spectra, predictions) add map layers without touching
    this module: ``KmlLayer("spectra", points=(KmlPoint(...),), lines=(KmlLine(...),))``.
    Texts are escaped; ``description`` is taken as HTML (build it with
    :func:`html.escape` for data texts).
    """

    name: str
    points: tuple = ()
    lines: tuple = ()
    description: str = ""
    visible: bool = True


# ------------------------------------------------------------------ helpers
def _val(v, fmt) -> str:
    if v is None or v is pd.NA:
        return ""
    if isinstance(v, float) and math.isnan(v):
        return ""
    if fmt is None:
        return str(v)
    try:
        return fmt.format(float(v))
    except (TypeError, ValueError):
        return str(v)


def _typed(v, kind) -> str:
    """A value as its KML ``SimpleField`` type writes it ("" when missing)."""
    if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)):
        return ""
    if kind == "double":
        try:
            f = float(v)
        except (TypeError, ValueError):
            return ""
        return "" if not math.isfinite(f) else format(f, ".10g")
    if kind == "int":
        try:
            return str(int(round(float(v))))
        except (TypeError, ValueError):
            return ""
    if kind == "bool":
        return "1" if str(v).strip().lower() in ("true", "1", "yes") else "0"
    return str(v)


#: Characters XML 1.0 does not allow in a document (C0 controls but tab, LF, CR; the
#: non-characters U+FFFE/U+FFFF; surrogates, which a character reference cannot name).
_XML_INVALID = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff\ud800-\udfff]")


def _xml_text(text):
    """``text`` with the characters XML cannot hold replaced by U+FFFD (a night, run or
    track name with a control character would make the whole KML unreadable).
    """
    if isinstance(text, str) and _XML_INVALID.search(text):
        return _XML_INVALID.sub("\ufffd", text)
    return text


def _sub(parent, tag, text=None, **attrib):
    el = ET.SubElement(parent, f"{{{KML_NS}}}{tag}",
                       {k: _xml_text(v) for k, v in attrib.items()})
    if text is not None:
        el.text = _xml_text(text)
    return el


def _id(prefix: str, key: str) -> str:
    """An XML id (NCName) for any curve id: a prefix and a hash."""
    return f"{prefix}{hashlib.sha1(key.encode('utf-8', 'surrogatepass')).hexdigest()[:16]}"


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


def _coords(lon, lat) -> str:
    return " ".join(f"{x:.7f},{y:.7f},0" for x, y in zip(lon, lat, strict=True))


def _href(path: str) -> str:
    """A relative link as balloon HTML takes it: percent-encoded, then HTML-escaped."""
    return html.escape(quote(path, safe="/."), quote=True)


def _lookat(b, lon, lat):
    """A LookAt over the points (straight down, range from their extent)."""
    lon = np.asarray(lon, float)
    lat = np.asarray(lat, float)
    ok = np.isfinite(lon) & np.isfinite(lat)
    if not ok.any():
        return
    lon, lat = lon[ok], lat[ok]
    lo, la = 0.5 * (lon.min() + lon.max()), 0.5 * (lat.min() + lat.max())
    ext = max((lat.max() - lat.min()) * 111_195.0,
              (lon.max() - lon.min()) * 111_195.0 * math.cos(math.radians(la)))
    b.open("LookAt")
    b.leaf("longitude", f"{lo:.7f}")
    b.leaf("latitude", f"{la:.7f}")
    b.leaf("altitude", "0")
    b.leaf("heading", "0")
    b.leaf("tilt", "0")
    b.leaf("range", f"{max(1.6 * ext, 800.0):.0f}")
    b.leaf("altitudeMode", "relativeToGround")
    b.close()


def _styles(b, icon_href: dict):
    """Per class a StyleMap (label shown on hover only) and the line styles;
    ``icon_href``: mode -> the icon's link.
    """
    colours = [(c, CLASS_COLOURS[c], 0.9, 6) for c in CLASS_ORDER] + \
        [("invalid", INVALID_COLOUR, 0.6, 2)]
    for name, colour, scale, width in colours:
        for kind, label in (("n", 0.0), ("h", 1.0)):
            b.open("Style", id=f"curve_{name}_{kind}")
            b.open("IconStyle")
            b.leaf("color", colour)
            b.leaf("scale", f"{scale if kind == 'n' else scale * 1.3:.2f}")
            b.open("Icon")
            b.variant("href", icon_href)
            b.close()
            b.close()
            b.open("LabelStyle")
            b.leaf("scale", f"{label:.1f}")
            b.close()
            b.open("LineStyle")
            b.leaf("color", colour)
            b.leaf("width", f"{width}")
            b.close()
            b.close()
        b.open("StyleMap", id=f"curve_{name}")
        for key, kind in (("normal", "n"), ("highlight", "h")):
            b.open("Pair")
            b.leaf("key", key)
            b.leaf("styleUrl", f"#curve_{name}_{kind}")
            b.close()
        b.close()
    b.open("Style", id="track")
    b.open("LineStyle")
    b.leaf("color", "ff707070")
    b.leaf("width", "2")
    b.close()
    b.close()


_FIELDS = tuple((c, k) for c, _, _, k in _KEY_VALUES) + _EXTRA_FIELDS


def _schema(b, sid):
    b.open("Schema", name="curve", id=sid)
    for col, kind in _FIELDS:
        b.leaf("SimpleField", name=col, type=kind)
    b.close()


def _typed_fields(row) -> list:
    """``(column, text)`` of the typed fields of a curve that have a value."""
    out = []
    for col, kind in _FIELDS:
        text = _typed(getattr(row, col, None), kind)
        if text != "":
            out.append((col, text))
    return out


def _reasons_words(reason) -> str:
    codes = [c for c in str(reason or "").split(";") if c]
    return "; ".join(f"{c}: {REASONS.get(c, 'unknown reason')}" for c in codes)


def _snippet(row) -> str:
    if str(getattr(row, "reject_reason", "") or ""):
        return f"rejected: {str(row.reject_reason).replace(';', ', ')}"
    parts = [str(row.friction_class), f"f={_val(row.cof_half_slip, '{:.3f}')}"]
    v = _val(getattr(row, "train_speed_kmh", None), "{:.0f}")
    if v:
        parts.append(f"{v} km/h")
    return ", ".join(parts)


def _balloons(row, links: dict) -> dict:
    """The balloon HTML of each mode (:func:`_balloon`), its table made once."""
    table = _balloon_table(row)
    return {m: _balloon(row, lk, table) for m, lk in links.items()}


def _balloon_table(row) -> tuple:
    """(head, table) of a curve's balloon HTML (the same in every mode)."""
    cells = []
    for col, label, fmt, _ in _KEY_VALUES:
        if col == "reject_reason":
            continue
        text = _val(getattr(row, col, None), fmt)
        if text:
            cells.append(f"<tr><td>{label}</td><td><b>{html.escape(text)}</b></td></tr>")
    head = ""
    if str(getattr(row, "reject_reason", "") or ""):
        head = ("<p><b>rejected</b>: " + html.escape(_reasons_words(row.reject_reason))
                + "</p>")
    return head, f"<table>{''.join(cells)}</table>"


def _balloon(row, links: dict, table: tuple | None = None) -> str:
    """The balloon HTML of a curve; every text from the data is escaped (a night or run
    name is text, never markup), every link percent-encoded.  ``links``: label -> href
    of the files that exist; ``table``: its :func:`_balloon_table` when made already.
    """
    head, cells = table if table is not None else _balloon_table(row)
    pic = links.get("picture")
    img = f'<img src="{_href(pic)}" width="{PICTURE_WIDTH}"/><br/>' if pic else ""
    foot = " | ".join(f'<a href="{_href(h)}">{html.escape(k)}</a>'
                      for k, h in links.items() if k != "picture")
    return f"{head}{img}{cells}{foot}"


def _extended(b, row, sid):
    b.open("ExtendedData")
    b.open("SchemaData", schemaUrl=f"#{sid}")
    b.leaves("SimpleData", "name", _typed_fields(row))
    b.close()
    b.close()


def legend_html(limits) -> str:
    """The legend of the classes and their COF limits (thesis Table 5.3)."""
    low, high = limits
    rows = [("high", f"COF &gt; {high:g}"), ("medium", f"{low:g} &le; COF &le; {high:g}"),
            ("low", f"COF &lt; {low:g}")]
    items = "".join(f'<tr><td><font color="{RGB_COLOURS[c]}">&#9679;</font> {c}</td>'
                    f"<td>{t}</td></tr>" for c, t in rows)
    return ("<p>Friction class of each curve from its COF at half the maximum slip "
            "(thesis Table 5.3).</p><table>" + items
            + '<tr><td><font color="#909090">&#9679;</font> rejected</td>'
              "<td>hidden folder, reasons in the balloon</td></tr></table>"
            "<p>Thick coloured lines: the track covered by each curve.  Labels (cycle "
            "numbers) show on hover.</p>")


def icon_png() -> bytes:
    """The placemark icon: a white disc with a dark rim on transparency (tinted by
    ``IconStyle/color``).
    """
    n = 64
    img = np.zeros((n, n, 4), np.uint8)
    cv2.circle(img, (n // 2, n // 2), n // 2 - 3, (40, 40, 40, 255), -1, cv2.LINE_AA)
    cv2.circle(img, (n // 2, n // 2), n // 2 - 8, (255, 255, 255, 255), -1, cv2.LINE_AA)
    return cv2.imencode(".png", img)[1].tobytes()


def legend_png(limits) -> bytes:
    """The legend as a picture for the ScreenOverlay."""
    low, high = limits
    rows = [("high", f"COF > {high:g}", RGB_COLOURS["high"]),
            ("medium", f"{low:g} - {high:g}", RGB_COLOURS["medium"]),
            ("low", f"COF < {low:g}", RGB_COLOURS["low"]),
            ("rejected", "hidden folder", "#909090")]
    w, h = 250, 36 + 26 * len(rows)
    img = np.full((h, w, 4), (255, 255, 255, 225), np.uint8)
    cv2.putText(img, "COF at half max slip", (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.5,
                (0, 0, 0, 255), 1, cv2.LINE_AA)
    for i, (name, text, rgb) in enumerate(rows):
        y = 44 + 26 * i
        bgr = tuple(int(rgb[k:k + 2], 16) for k in (5, 3, 1)) + (255,)
        cv2.circle(img, (18, y - 5), 8, bgr, -1, cv2.LINE_AA)
        cv2.putText(img, f"{name}", (34, y), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0, 255),
                    1, cv2.LINE_AA)
        cv2.putText(img, text, (110, y), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (60, 60, 60, 255),
                    1, cv2.LINE_AA)
    return cv2.imencode(".png", img)[1].tobytes()


def _screen_overlay(b, href: dict):
    b.open("ScreenOverlay")
    b.leaf("name", "legend")
    b.open("Icon")
    b.variant("href", href)
    b.close()
    b.leaf("overlayXY", x="0", y="0", xunits="fraction", yunits="fraction")
    b.leaf("screenXY", x="10", y="30", xunits="pixels", yunits="pixels")
    b.leaf("size", x="0", y="0", xunits="pixels", yunits="pixels")
    b.close()


def _extra_layer(b, layer: KmlLayer):
    b.open("Folder")
    b.leaf("name", str(layer.name))
    if not layer.visible:
        b.leaf("visibility", "0")
    if layer.description:
        b.leaf("description", layer.description)
    for k, p in enumerate(layer.points):
        sid = _id("xp", f"{layer.name}/{k}")
        b.open("Placemark")
        b.leaf("name", str(p.name))
        if p.snippet:
            b.leaf("Snippet", str(p.snippet), maxLines="1")
        if p.description:
            b.leaf("description", p.description)
        if p.when:
            b.open("TimeStamp")
            b.leaf("when", str(p.when))
            b.close()
        b.open("Style", id=sid)
        b.open("IconStyle")
        b.leaf("color", p.colour)
        b.close()
        b.close()
        if p.data:
            b.open("ExtendedData")
            for name, text in p.data:
                b.open("Data", name=str(name))
                b.leaf("value", str(text))
                b.close()
            b.close()
        b.open("Point")
        b.leaf("coordinates", _coords([p.lon], [p.lat]))
        b.close()
        b.close()
    for k, line in enumerate(layer.lines):
        b.open("Placemark")
        b.leaf("name", str(line.name))
        if line.description:
            b.leaf("description", line.description)
        if line.begin or line.end:
            b.open("TimeSpan")
            if line.begin:
                b.leaf("begin", str(line.begin))
            if line.end:
                b.leaf("end", str(line.end))
            b.close()
        b.open("Style", id=_id("xl", f"{layer.name}/{k}"))
        b.open("LineStyle")
        b.leaf("color", line.colour)
        b.leaf("width", f"{line.width:g}")
        b.close()
        b.close()
        b.open("LineString")
        b.leaf("tessellate", "1")
        b.leaf("coordinates", _coords(line.lon, line.lat))
        b.close()
        b.close()
    b.close()


# ------------------------------------------------------------------ the document
def _links(row, mode: str, packed: frozenset) -> dict:
    """Label -> href of the files of a curve that exist (see the module table)."""
    up = "../" if mode == "kmz" else ""
    out = {}
    pic = str(getattr(row, "picture_path", "") or "")
    if mode == "kmz":
        if row.curve_id in packed:
            out["picture"] = picture_member(row.night, row.run, row.seq)
    elif pic:
        out["picture"] = pic
    clip = str(getattr(row, "clip_path", "") or "")
    if clip:
        out["camera-1 clip"] = up + clip
    if pic:
        out["picture (full size)"] = up + pic
    tsv = str(getattr(row, "tsv_path", "") or "")
    if tsv:
        out["curve samples (TSV)"] = up + tsv
    return out


def build_kml_document(classifier: pd.DataFrame, tracks=None, pictures=frozenset(), *,
                       mode: str = "kmz", limits=(LOW_LIMIT, HIGH_LIMIT),
                       extra_layers=(), kmz_name: str = "campaign.kmz",
                       part: str = "curves", layers_name: str = LAYERS_KML) -> bytes:
    """Build a KML document (UTF-8 bytes) of ``campaign.kmz`` or ``campaign.kml``.

    One mode of :func:`build_kml_documents` (same parameters; ``mode``: which file,
    ``part``: the main or the layers document).
    """
    if mode not in ("kmz", "kml"):
        raise ValueError(f"Invalid value {mode!r} for mode. Allowed values are 'kmz', 'kml'.")
    return build_kml_documents(classifier, tracks, pictures, modes=(mode,), limits=limits,
                               extra_layers=extra_layers, kmz_name=kmz_name,
                               part=part, layers_name=layers_name)[mode]


def build_kml_documents(classifier: pd.DataFrame, tracks=None, pictures=frozenset(), *,
                        modes=("kml", "kmz"), limits=(LOW_LIMIT, HIGH_LIMIT),
                        extra_layers=(), kmz_name: str = "campaign.kmz",
                        part: str = "curves", layers_name: str = LAYERS_KML) -> dict:
    """Build the KML documents (UTF-8 bytes) of ``campaign.kml`` and ``campaign.kmz``.

    The document is written once for all ``modes`` as KML text (:class:`_TextKml`: the
    bytes ElementTree writes for the same tree, indented with one space); the texts that
    differ between the files (icon and legend hrefs, the links of each balloon: module
    table) are per-mode slots filled when each document is joined, so each document is
    byte for byte the one a build for that mode alone gives (``_build`` with
    :class:`_EtreeKml`, the plain tree, is the reference of the tests).

    Parameters
    ----------
    classifier : pandas.DataFrame
        The classifier table (contract B.1) with ``seq`` and, for links, the path
        columns of :func:`trispec.reports.classifier.with_output_paths` (missing
        columns: no links).
    tracks : dict, optional
        ``(night, run) -> {"utc_ns", "lat", "lon"}`` arrays of the accepted GPS fixes
        (``RunResult.signals["gps"]``).
    pictures : set of str
        Curve ids whose picture is packed in the KMZ (:func:`picture_member`).
    modes : sequence of {'kmz', 'kml'}
        The files to build (module table: the links differ).
    limits : (float, float)
        COF limits low/high of the classes, for the legend.
    extra_layers : sequence of KmlLayer
        Extra top-level folders, after the nights.
    kmz_name : str
        The KMZ's file name, for the icon links of the KML.
    part : {'curves', 'layers'}
        The main document (a Placemark per valid located curve and nothing else, as
        output contract B asks, with a NetworkLink to the layers document) or the
        layers document (tracks, rejected cycles, ``extra_layers``).
    layers_name : str
        The file name of the KML's layers document (its NetworkLink href).

    Returns
    -------
    dict
        mode -> document bytes.
    """
    modes = tuple(modes)
    for mode in modes:
        if mode not in ("kmz", "kml"):
            raise ValueError(f"Invalid value {mode!r} for mode. Allowed values are 'kmz', "
                             "'kml'.")
    return _build(_TextKml(modes), classifier, tracks, pictures, modes=modes, limits=limits,
                  extra_layers=extra_layers, kmz_name=kmz_name, part=part,
                  layers_name=layers_name)


def _build(b, classifier, tracks, pictures, *, modes, limits, extra_layers,
           kmz_name, part="curves", layers_name=LAYERS_KML) -> dict:
    """The documents of :func:`build_kml_documents`, written through the builder ``b``
    (:class:`_TextKml`; :class:`_EtreeKml` is the plain reference).

    ``part`` ``"curves"``: the main document (legend, a Placemark per valid located
    curve, a NetworkLink to the layers document when it has anything); ``"layers"``:
    the tracks, the rejected cycles and the extra layers (module docstring).
    """
    if part not in ("curves", "layers"):
        raise ValueError(f"Invalid value {part!r} for part. Allowed values are 'curves', "
                         "'layers'.")
    curves, layers = part == "curves", part == "layers"
    tracks = tracks or {}
    packed = frozenset(pictures)
    files = {m: "" if m == "kmz" else f"{kmz_name}/" for m in modes}
    b.open("Document")
    df = classifier.copy()
    for col in ("seq", "friction_class", "reject_reason", "lat", "lon", "start_utc",
                "stop_utc", "cof_half_slip"):
        if col not in df.columns:
            df[col] = np.nan
    df["_valid"] = valid_mask(df)
    df["_located"] = (pd.to_numeric(df["lat"], errors="coerce").notna()
                      & pd.to_numeric(df["lon"], errors="coerce").notna())
    df["night"] = df["night"].astype(str)
    df["run"] = df["run"].astype(str)
    # the rows as itertuples gives them, made once (not once per class folder)
    df["_pos"] = np.arange(len(df))
    records = _records(df)
    # the selections below read only these columns: made on them alone (the same rows,
    # without taking every column of the classifier at each step)
    df = df[[c for c in ("night", "run", "seq", "friction_class", "lat", "lon", "track",
                         "direction", "_valid", "_located", "_pos") if c in df.columns]]
    n_ok = int((df["_valid"] & df["_located"]).sum())
    n_bad = int((~df["_valid"] & df["_located"]).sum())
    n_runs = df[['night', 'run']].drop_duplicates().shape[0]
    if curves:
        b.leaf("name", "TriSpec traction curves")
        b.leaf("open", "1")
        b.leaf("Snippet", f"{n_ok} valid located curves of {len(df)} cycles, "
               f"{n_runs} runs", maxLines="1")
        b.leaf("description", legend_html(limits))
    else:
        b.leaf("name", "TriSpec tracks, rejected cycles and other layers")
        b.leaf("Snippet", f"measured tracks, {n_bad} rejected located cycles of "
               f"{len(df)}, {n_runs} runs", maxLines="1")
    loc = df[df["_located"]]
    _lookat(b, pd.to_numeric(loc["lon"]), pd.to_numeric(loc["lat"]))
    _styles(b, {m: f + ICON_MEMBER for m, f in files.items()})
    if curves:
        _screen_overlay(b, {m: f + LEGEND_MEMBER for m, f in files.items()})
    runs = sorted({(n, r) for n, r in zip(df["night"], df["run"], strict=True)}
                  | {(str(n), str(r)) for n, r in tracks})
    night_open = None
    for night, run in runs:   # sorted: the runs of a night follow each other
        if night != night_open:
            if night_open is not None:
                b.close()
            b.open("Folder")
            b.leaf("name", night)
            nsub = loc[loc["night"] == night]
            _lookat(b, pd.to_numeric(nsub["lon"]), pd.to_numeric(nsub["lat"]))
            night_open = night
        b.open("Folder")
        b.leaf("name", run)
        sub = df[(df["night"] == night) & (df["run"] == run)]
        sub = sub.sort_values("seq", kind="stable")
        ok = sub[sub["_valid"] & sub["_located"]]
        bad = sub[~sub["_valid"] & sub["_located"]]
        desc = [f"{len(sub)} cycles, {int(sub['_valid'].sum())} valid, "
                f"{len(ok)} valid and located"]
        for col in ("track", "direction"):
            if col in sub and len(sub) and str(sub[col].iloc[0] or "") not in ("", "nan"):
                desc.append(f"{col}: {sub[col].iloc[0]}")
        b.leaf("Snippet", desc[0], maxLines="1")
        b.leaf("description", "<br/>".join(html.escape(d) for d in desc))
        trk = tracks.get((night, run))
        rsub = sub[sub["_located"]]
        lons = list(pd.to_numeric(rsub["lon"]))
        lats = list(pd.to_numeric(rsub["lat"]))
        if trk is not None:  # thinned as stored, so fresh and stored runs agree
            keep = one_per_second(trk["utc_ns"])
            lons += list(np.asarray(trk["lon"], float)[keep])
            lats += list(np.asarray(trk["lat"], float)[keep])
        _lookat(b, lons, lats)
        for cls in CLASS_ORDER if curves else ():
            members = ok[ok["friction_class"] == cls]
            if members.empty:
                continue
            name = f"{cls} - {night}/{run}"
            sid = _curve_container(b, name)
            for pos in members["_pos"]:
                row = records[pos]
                _placemark(b, row, f"#curve_{cls}", _links_by_mode(row, modes, packed), sid)
            b.close()
        if layers and trk is not None and len(trk["lat"]) >= 2:
            b.open("Folder")
            b.leaf("name", f"track - {night}/{run}")
            t, lat, lon = (np.asarray(trk[k]) for k in ("utc_ns", "lat", "lon"))
            keep = one_per_second(t)
            t, lat, lon = t[keep], lat[keep], lon[keep]
            b.open("Placemark")
            b.leaf("name", "measured track")
            b.leaf("styleUrl", "#track")
            b.open("LineString")
            b.leaf("tessellate", "1")
            b.leaf("coordinates", _coords(lon, lat))
            b.close()
            b.close()
            for pos in ok["_pos"]:
                row = records[pos]
                t0 = pd.Timestamp(row.start_utc).value
                t1 = pd.Timestamp(row.stop_utc).value
                i0, i1 = np.searchsorted(t, [t0, t1], side="left")
                sel = slice(max(i0 - 1, 0), min(i1 + 1, len(t)))
                if sel.stop - sel.start < 2:
                    continue
                b.open("Placemark")
                b.leaf("name", f"{int(row.seq)} ({row.friction_class})")
                b.leaf("Snippet", str(row.curve_id), maxLines="1")
                b.open("TimeSpan")  # KML 2.2 order: TimePrimitive before styleUrl
                b.leaf("begin", str(row.start_utc))
                b.leaf("end", str(row.stop_utc))
                b.close()
                b.leaf("styleUrl", f"#curve_{row.friction_class}"
                       if row.friction_class in CLASS_COLOURS else "#curve_invalid")
                b.open("LineString")
                b.leaf("tessellate", "1")
                b.leaf("coordinates", _coords(lon[sel], lat[sel]))
                b.close()
                b.close()
            b.close()
        if layers and not bad.empty:
            sid = _curve_container(b, f"rejected - {night}/{run}", hidden=True)
            for pos in bad["_pos"]:
                row = records[pos]
                _placemark(b, row, "#curve_invalid", _links_by_mode(row, modes, packed), sid,
                           hidden=True)
            b.close()
        b.close()   # the run's folder
    if night_open is not None:
        b.close()
    if layers:
        for layer in extra_layers:
            _extra_layer(b, layer)
    elif has_layers(tracks, n_bad, extra_layers):
        # inside a Folder: GDAL's LIBKML driver (QGIS) takes a KMZ whose document has a
        # NetworkLink at its top level for one of its own multi-layer KMZs and reads
        # only the linked files, not the curves (checked with pyogrio)
        b.open("Folder")
        b.leaf("name", "more layers")
        b.open("NetworkLink")
        b.leaf("name", "tracks, rejected cycles and other layers")
        b.leaf("open", "0")
        b.leaf("Snippet", "the measured GPS track of each run with the stretch of every "
               "curve, the rejected cycles (hidden) and the other stages' layers",
               maxLines="1")
        b.open("Link")
        b.variant("href", {m: layers_name if m == "kml" else LAYERS_MEMBER for m in modes})
        b.close()
        b.close()
        b.close()
    b.close()   # Document
    return b.documents()


def has_layers(tracks, n_rejected: int, extra_layers) -> bool:
    """Whether the layers document has anything: a track of two fixes or more, a
    rejected located cycle, or an extra layer.
    """
    return bool(n_rejected or tuple(extra_layers)
                or any(len(t["lat"]) >= 2 for t in (tracks or {}).values()))


def _serialisation_error(text):
    """ElementTree's error for a text or attribute it cannot write."""
    return TypeError(f"cannot serialize {text!r} (type {type(text).__name__})")


_INDENT = ["\n" + " " * k for k in range(64)]


class _TextKml:
    r"""Writes the KML text directly: the bytes of :class:`_EtreeKml` (the tree, then
    ``ET.indent(space=" ")`` and ``ET.tostring(encoding="utf-8", xml_declaration=True)``)
    without the tree.

    Why the same bytes: ElementTree writes an element as ``<tag`` and its attributes
    in insertion order (``_escape_attrib``), then ``>``, its text (``_escape_cdata``),
    its children and ``</tag>``, or `` />`` when it has neither text nor children;
    ``ET.indent`` gives an element with children the text ``\n`` + one space per
    level of its children and each child that tail, the last child the tail of its
    parent's level, and leaves the texts of elements without children as they are.
    Here each element is written in document order with those same pieces: an opened
    element's start tag is closed with ``>`` by its first child (or with `` />`` by
    :meth:`close` when it has none).  The root ``kml`` carries the default namespace
    ``xmlns`` ElementTree declares.  Texts that differ between the modes (``variant``)
    are slots filled per mode when the documents are joined, each as that mode's own
    leaf (`` />`` when empty).  Non-string texts raise ElementTree's ``TypeError``.
    """

    def __init__(self, modes):
        self.modes = tuple(modes)
        self.parts = ["<?xml version='1.0' encoding='utf-8'?>\n<kml xmlns=\""
                      + _escape_attrib(KML_NS) + '"']
        self.tags = ["kml"]
        self.has_child = [False]
        self.slots = []   # (index in parts, tag, {mode: text})
        self._heads = {}  # (tag, attribute items) -> start tag without its ">"
        self._leaf_heads = {}   # (tag, attribute) -> {value: start tag} of leaves()

    def _child(self) -> None:
        """Close the open start tag (first child) and indent to the child's level."""
        if self.has_child[-1]:
            self.parts.append(_INDENT[len(self.tags)])
        else:
            self.has_child[-1] = True
            self.parts.append(">" + _INDENT[len(self.tags)])

    def _head(self, tag, attrs) -> str:
        """``<tag`` and its attributes (made once per distinct tag and attributes)."""
        key = (tag, *attrs.items())
        head = self._heads.get(key)
        if head is None:
            head = "<" + tag
            for k, v in attrs.items():
                if not isinstance(v, str):
                    raise _serialisation_error(v)
                head += f' {k}="{_escape_attrib(v)}"'
            self._heads[key] = head
        return head

    def open(self, tag, **attrs) -> None:
        self._child()
        self.parts.append(self._head(tag, attrs) if attrs else "<" + tag)
        self.tags.append(tag)
        self.has_child.append(False)

    def close(self) -> None:
        tag = self.tags.pop()
        if self.has_child.pop():
            self.parts.append(_INDENT[len(self.tags)] + "</" + tag + ">")
        else:
            self.parts.append(" />")

    def leaf(self, tag, text=None, **attrs) -> None:
        self._child()
        head = self._head(tag, attrs) if attrs else "<" + tag
        if text:
            if not isinstance(text, str):
                raise _serialisation_error(text)
            self.parts.append(head + ">" + _escape_cdata(text) + "</" + tag + ">")
        else:
            if text is not None and not isinstance(text, str):
                raise _serialisation_error(text)
            self.parts.append(head + " />")

    def leaves(self, tag, attr, items) -> None:
        """``leaf(tag, text, **{attr: value})`` for each ``(value, text)`` of ``items``."""
        items = list(items)
        if not items:
            return
        self._child()
        ind = _INDENT[len(self.tags)]
        close = "</" + tag + ">"
        heads = self._leaf_heads.setdefault((tag, attr), {})
        pieces = []
        for value, text in items:
            head = heads.get(value) if isinstance(value, str) else None
            if head is None:
                head = self._head(tag, {attr: value})
                if isinstance(value, str):
                    heads[value] = head
            if text:
                if not isinstance(text, str):
                    raise _serialisation_error(text)
                pieces.append(head + ">" + _escape_cdata(text) + close)
            else:
                if text is not None and not isinstance(text, str):
                    raise _serialisation_error(text)
                pieces.append(head + " />")
        self.parts.append(ind.join(pieces))

    def variant(self, tag, texts: dict) -> None:
        """A leaf whose text is ``texts[mode]`` in each mode's document."""
        values = set(texts.values())
        if len(values) == 1:
            self.leaf(tag, values.pop())
            return
        self._child()
        for text in values:
            if not isinstance(text, str):
                raise _serialisation_error(text)
        self.slots.append((len(self.parts), tag, texts))
        self.parts.append("")

    def documents(self) -> dict:
        """Mode -> document bytes (the root closed, a final newline)."""
        while self.tags:
            self.close()
        out = {}
        for m in self.modes:
            parts = self.parts
            if self.slots:
                parts = parts[:]
                for i, tag, texts in self.slots:
                    text = texts[m]
                    parts[i] = (f"<{tag}>{_escape_cdata(text)}</{tag}>" if text
                                else f"<{tag} />")
            out[m] = ("".join(parts) + "\n").encode("utf-8", "xmlcharrefreplace")
        return out


class _EtreeKml:
    """The plain builder: an ElementTree, indented and written once per mode.

    The reference of :class:`_TextKml` (``tests/test_campaign_stage_speed.py``).
    """

    def __init__(self, modes):
        self.modes = tuple(modes)
        ET.register_namespace("", KML_NS)
        self.root = ET.Element(f"{{{KML_NS}}}kml")
        self.stack = [self.root]
        self.variants = []

    def open(self, tag, **attrs) -> None:
        self.stack.append(_sub(self.stack[-1], tag, **attrs))

    def close(self) -> None:
        self.stack.pop()

    def leaf(self, tag, text=None, **attrs) -> None:
        _sub(self.stack[-1], tag, text, **attrs)

    def leaves(self, tag, attr, items) -> None:
        for value, text in items:
            self.leaf(tag, text, **{attr: value})

    def variant(self, tag, texts: dict) -> None:
        self.variants.append((_sub(self.stack[-1], tag), texts))

    def documents(self) -> dict:
        ET.indent(self.root, space=" ")
        out = {}
        for m in self.modes:
            for el, texts in self.variants:
                el.text = _xml_text(texts[m])
            out[m] = ET.tostring(self.root, encoding="utf-8", xml_declaration=True) + b"\n"
        return out


def _records(df: pd.DataFrame) -> list:
    """``list(df.itertuples(index=False))``: the same row objects, made once."""
    return list(df.itertuples(index=False))


def _links_by_mode(row, modes, packed) -> dict:
    """The links of a curve in each mode (:func:`_links`)."""
    return {m: _links(row, m, packed) for m in modes}


def _escape_attrib(text: str) -> str:
    """An attribute value as ElementTree escapes it (``ET._escape_attrib``), after
    :func:`_xml_text`.
    """
    text = _xml_text(text)
    for a, b in (("&", "&amp;"), ("<", "&lt;"), (">", "&gt;"), ('"', "&quot;"),
                 ("\r", "&#13;"), ("\n", "&#10;"), ("\t", "&#09;")):
        if a in text:
            text = text.replace(a, b)
    return text


def _escape_cdata(text: str) -> str:
    """Text as ElementTree escapes it in an element (``xml.etree.ElementTree._escape_cdata``),
    after :func:`_xml_text`.
    """
    text = _xml_text(text)
    if "&" in text:
        text = text.replace("&", "&amp;")
    if "<" in text:
        text = text.replace("<", "&lt;")
    if ">" in text:
        text = text.replace(">", "&gt;")
    return text


def _curve_container(b, name: str, hidden: bool = False):
    """A container of curve placemarks with its own typed Schema.

    A ``Document`` rather than a ``Folder``: GDAL's LIBKML driver takes the field
    types of a layer from the Schema of the layer's own Document (in a KMZ it does not
    resolve a ``#id`` Schema elsewhere in ``doc.kml``), so each class container
    carries the Schema ``curve`` (KML 2.2 allows a Document inside a Folder).  Left
    open: the caller adds the placemarks and closes it.
    """
    sid = _id("s", name)
    b.open("Document")
    b.leaf("name", name)
    if hidden:
        b.leaf("visibility", "0")
    _schema(b, sid)
    return sid


def _placemark(b, row, style: str, links: dict, sid: str, hidden: bool = False):
    """A curve's Placemark; ``links``: mode -> its links (the balloon of each mode is a
    variant text of the builder).
    """
    b.open("Placemark", id=_id("c", str(row.curve_id)))
    b.leaf("name", str(int(row.seq)) if pd.notna(row.seq) else str(row.curve_id))
    if hidden:
        b.leaf("visibility", "0")
    b.leaf("Snippet", _snippet(row), maxLines="1")
    b.variant("description", _balloons(row, links))
    if str(row.start_utc) not in ("", "nan", "None"):
        b.open("TimeStamp")
        b.leaf("when", str(row.start_utc))
        b.close()
    b.leaf("styleUrl", style)
    _extended(b, row, sid)
    b.open("Point")
    b.leaf("coordinates", _coords([float(row.lon)], [float(row.lat)]))
    b.close()
    b.close()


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


def _with_paths(classifier, out_dir):
    from .classifier import with_output_paths

    if out_dir is None:
        return classifier
    if all(c in classifier.columns for c in ("picture_path", "tsv_path", "clip_path")):
        return classifier
    return with_output_paths(classifier, out_dir)


def _kmz_pictures(df: pd.DataFrame, picture_dir) -> dict:
    """The pictures found of the located curves: curve id -> (member name, JPEG bytes)."""
    members = {}
    if picture_dir is not None and len(df):
        located = df[pd.to_numeric(df["lat"], errors="coerce").notna().to_numpy()]
        for row in located.itertuples(index=False):
            png = Path(picture_dir) / str(row.night) / str(row.run) / "curves" / \
                f"{int(row.seq):04d}.png"
            if png.is_file():
                data = _jpeg(png)
                if data is not None:
                    members[row.curve_id] = (picture_member(row.night, row.run, row.seq), data)
    return members


def _write_kmz_archive(path: Path, doc: bytes, members: dict, limits,
                       layers: bytes | None = None) -> Path:
    """The KMZ (zip) of ``doc`` (first, as Google Earth and GDAL take the first KML of
    the archive), the layers document, icon, legend and the packed pictures,
    atomically.
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        with zipfile.ZipFile(tmp, "w") as zf:
            for name, data in (("doc.kml", doc), (LAYERS_MEMBER, layers)):
                if data is None:
                    continue
                info = zipfile.ZipInfo(name, _ZIP_TIME)
                info.compress_type = zipfile.ZIP_DEFLATED
                zf.writestr(info, data)
            for name, data in ((ICON_MEMBER, icon_png()), (LEGEND_MEMBER, legend_png(limits))):
                info = zipfile.ZipInfo(name, _ZIP_TIME)
                zf.writestr(info, data)
            for _, (name, data) in sorted(members.items()):
                info = zipfile.ZipInfo(name, _ZIP_TIME)
                info.compress_type = zipfile.ZIP_STORED  # JPEG does not deflate
                zf.writestr(info, data)
    return path


def write_kmz(path, classifier: pd.DataFrame, tracks=None, picture_dir=None, *,
              out_dir=None, limits=(LOW_LIMIT, HIGH_LIMIT), extra_layers=()) -> Path:
    """Write ``campaign.kmz`` atomically.

    Parameters
    ----------
    path : path-like
        The KMZ file.
    classifier : pandas.DataFrame
        The campaign's classifier table (with the path columns, or they are found
        under ``out_dir``).
    tracks : dict, optional
        See :func:`build_kml_document`.
    picture_dir : path-like, optional
        The output folder holding ``<night>/<run>/curves/<seq>.png``; the pictures
        of located curves (valid and rejected) found there are packed (none when
        ``None``, e.g. ``run --skip pictures``).
    out_dir : path-like, optional
        The output folder in which the linked clips and TSVs are looked for
        (default: ``picture_dir``).
    limits : (float, float)
        The class limits for the legend.
    extra_layers : sequence of KmlLayer
        Extra top-level folders (other stages' map layers), see :class:`KmlLayer`.
    """
    df = _with_paths(classifier, out_dir if out_dir is not None else picture_dir)
    members = _kmz_pictures(df, picture_dir)
    doc, layers = (build_kml_document(df, tracks, frozenset(members), mode="kmz",
                                      limits=limits, extra_layers=extra_layers, part=part)
                   for part in ("curves", "layers"))
    return _write_kmz_archive(path, doc, members, limits,
                              layers if _has_link(doc) else None)


def _has_link(doc: bytes) -> bool:
    """Whether the main document links the layers document (:func:`has_layers`)."""
    return b"<NetworkLink>" in doc


def layers_path(kml_path) -> Path:
    """The layers document beside a KML: ``campaign.kml`` -> ``campaign_layers.kml``."""
    kml_path = Path(kml_path)
    return kml_path.with_name(f"{kml_path.stem}_layers.kml")


def write_kml_file(path, classifier: pd.DataFrame, tracks=None, *, out_dir=None,
                   limits=(LOW_LIMIT, HIGH_LIMIT), extra_layers=()) -> Path:
    """Write ``campaign.kml`` (the KMZ's document with links to the files beside it) and,
    when it links one, its layers document :func:`layers_path` beside it.
    """
    path = Path(path)
    df = _with_paths(classifier, out_dir if out_dir is not None else path.parent)
    lname = layers_path(path).name
    doc, layers = (build_kml_document(df, tracks, mode="kml", limits=limits,
                                      extra_layers=extra_layers, part=part,
                                      layers_name=lname)
                   for part in ("curves", "layers"))
    if _has_link(doc):
        atomic_write_bytes(layers_path(path), layers)
    else:
        layers_path(path).unlink(missing_ok=True)
    atomic_write_bytes(path, doc)
    return path


def write_kml_and_kmz(kml_path, kmz_path, classifier: pd.DataFrame, tracks=None,
                      picture_dir=None, *, out_dir=None, limits=(LOW_LIMIT, HIGH_LIMIT),
                      extra_layers=(), progress=None) -> tuple:
    """Write ``campaign.kml`` and ``campaign.kmz`` from one build of the document.

    The same files as :func:`write_kml_file` and :func:`write_kmz` (byte for byte:
    :func:`build_kml_documents`), in half the time.  ``kmz_path`` must be named as
    the KML's icon links say (``kmz_name``: its file name).  ``progress``: called
    with no argument once the KML is written.  Returns (kml path, kmz path).
    """
    kml_path, kmz_path = Path(kml_path), Path(kmz_path)
    df = _with_paths(classifier, out_dir if out_dir is not None else picture_dir)
    members = _kmz_pictures(df, picture_dir)
    docs, layers = (build_kml_documents(df, tracks, frozenset(members), modes=("kml", "kmz"),
                                        limits=limits, extra_layers=extra_layers,
                                        kmz_name=kmz_path.name, part=part,
                                        layers_name=layers_path(kml_path).name)
                    for part in ("curves", "layers"))
    linked = _has_link(docs["kml"])
    if linked:  # before the document that links it
        atomic_write_bytes(layers_path(kml_path), layers["kml"])
    else:  # nothing to link: no layers file of an earlier invocation left behind
        layers_path(kml_path).unlink(missing_ok=True)
    atomic_write_bytes(kml_path, docs["kml"])
    if progress is not None:
        progress()
    _write_kmz_archive(kmz_path, docs["kmz"], members, limits,
                       layers["kmz"] if linked else None)
    return kml_path, kmz_path
