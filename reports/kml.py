"""``campaign.kml``: one Placemark per valid curve at its start position.

Placemarks sit in folders night / run, are coloured by friction class (red low,
orange medium, green high), carry a TimeStamp (Google Earth's time slider) and a
description with the key values of the classifier row.
"""

from __future__ import annotations

import html
import math

import pandas as pd
import simplekml

from .style import KML_CLASS_COLOURS as CLASS_COLOURS
from ..atomic import atomic_path
from ..pipeline.stats import valid_mask

#: KML colours (aabbggrr) per friction class.


def _fmt(v, nd=3):
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    return "" if math.isnan(f) else f"{f:.{nd}f}"


def build_kml(classifier: pd.DataFrame) -> simplekml.Kml:
    """A KML document with a Placemark per valid, located curve."""
    # simplekml numbers its element ids from a process-wide counter; start it at 0 so
    # the same results always give a byte-identical file (reprocessing, workers).
    simplekml.base.Kmlable._globalid = 0
    kml = simplekml.Kml(name="TriSpec traction curves")
    styles = {}
    for cls, colour in CLASS_COLOURS.items():
        st = simplekml.Style()
        st.iconstyle.color = colour
        st.iconstyle.scale = 0.8
        st.iconstyle.icon.href = "http://maps.google.com/mapfiles/kml/shapes/placemark_circle.png"
        styles[cls] = st
    ok = valid_mask(classifier) & classifier["lat"].notna() & classifier["lon"].notna()
    folders = {}
    for row in classifier[ok].itertuples(index=False):  # one per curve
        key = (row.night, row.run)
        if key not in folders:
            nf = folders.get(row.night) or kml.newfolder(name=row.night)
            folders[row.night] = nf
            folders[key] = nf.newfolder(name=row.run)
        pm = folders[key].newpoint(name=row.curve_id, coords=[(row.lon, row.lat)])
        pm.timestamp.when = row.start_utc
        pm.description = (
            f"start {html.escape(str(row.start_utc))}<br/>"
            f"class {html.escape(str(row.friction_class))}<br/>"
            f"COF at half max slip {_fmt(row.cof_half_slip)}<br/>"
            f"max slip {_fmt(row.slip_max_pct, 2)} %<br/>"
            f"train speed {_fmt(row.train_speed_kmh, 1)} km/h<br/>"
            f"distance {_fmt(row.distance_m, 1)} m, duration {_fmt(row.duration_s, 2)} s")
        if row.friction_class in styles:
            pm.style = styles[row.friction_class]
    return kml


def write_kml(path, classifier: pd.DataFrame) -> None:
    """Write ``campaign.kml`` atomically."""
    kml = build_kml(classifier)
    with atomic_path(path) as tmp:
        kml.save(str(tmp))
