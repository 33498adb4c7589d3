"""``predictions.csv``, its report section and its KMZ layer (thesis 5.4.2.1, 7.2.2, 7.3.2).

Built from the table of :func:`trispec.pipeline.predictions.predictions_table`; nothing
is computed here but the layout.

* :func:`write_predictions_csv` writes ``OUT/predictions.csv`` atomically (comma
  separated, header, UTF-8, LF, floats ``%.6g``, text cells neutralised).
* :func:`predictions_html` returns a report section (an HTML fragment, every text
  escaped): braking per class, the representative curves on the measuring and the
  full-size wheel, low-friction detection, temperature.
* :func:`predictions_kml_folder` returns what a KMZ layer needs as plain data: one
  ``(name, lon, lat, description, style)`` per valid located curve, ``style`` one of
  :data:`DETECTION_STYLES` (the outcome of the 1 % detector against the class);
  :func:`predictions_kml_layer` wraps them as a ``trispec.reports.kmz.KmlLayer``.
"""

from __future__ import annotations

import html
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..atomic import atomic_open
from ..pipeline.stats import valid_mask
from .csvsafe import neutralise

__all__ = [
    "DETECTION_STYLES",
    "FLOAT_FORMAT",
    "predictions_html",
    "predictions_kml_folder",
    "predictions_kml_layer",
    "write_predictions_csv",
]

#: Significant digits written for floats.
FLOAT_FORMAT = "%.6g"

#: KML styles of the detection layer -> colour (aabbggrr): outcome of "call low where
#: COF(1 %) < threshold" against the curve's class.
DETECTION_STYLES = {
    "true_low": "ff0000ff",  # red: low, detected
    "missed_low": "ff00a5ff",  # orange: low, not detected
    "false_low": "ffff00ff",  # magenta: called low, is not
    "true_not_low": "ff00c000",  # green
}


def write_predictions_csv(path, table: pd.DataFrame) -> Path:
    """Write ``predictions.csv`` atomically; returns the path."""
    path = Path(path)
    with atomic_open(path, "w") as fh:
        neutralise(table).to_csv(fh, index=False, lineterminator="\n", float_format=FLOAT_FORMAT)
    return path


def _fmt(v, spec="{:.3g}") -> str:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return html.escape(str(v))
    return "" if not math.isfinite(x) else html.escape(spec.format(x))


def _pct(v) -> str:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return ""
    return "" if not math.isfinite(x) else f"{100 * x:+.1f} %"


def _rate(v) -> str:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return ""
    return "" if not math.isfinite(x) else f"{100 * x:.1f} %"


def _html_table(header, rows) -> str:
    if not rows:
        return '<p class="note">none</p>'
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _braking_rows(t: pd.DataFrame):
    b = t[(t["section"] == "braking") & (t["scope"].isin(["class", "campaign"]))]
    rows = []
    for (source, gid), g in b.groupby(["source", "id"], sort=True):
        q = g.set_index("quantity")

        def cell(name, pct=False, q=q):
            if name not in q.index:
                return ""
            r = q.loc[name]
            f = _pct if pct else _fmt
            return f"{f(r['value'])} ({f(r['q25'])} .. {f(r['q75'])})"

        n = int(q["n"].max()) if len(q) else 0
        rows.append(
            [
                html.escape(str(source)),
                html.escape(str(gid)),
                str(n),
                cell("f_at_15_pct"),
                cell("f_at_5_pct"),
                cell("f_max"),
                cell("gain_5_vs_15", True),
                cell("gain_opt_vs_15", True),
            ]
        )
    return rows


def _representative_rows(t: pd.DataFrame):
    c = t[(t["section"] == "curve") & (t["scope"].isin(["representative", "class"]))]
    rows = []
    for (cid, source), g in c.groupby(["id", "source"], sort=True):
        q = g.set_index("quantity")["value"]
        rows.append(
            [
                html.escape(str(cid)),
                html.escape(str(source)),
                _fmt(q.get("f_max")),
                _fmt(q.get("slip_at_f_max_pct"), "{:.2f}"),
                _fmt(q.get("f_at_15_pct")),
                _pct(q.get("gain_5_vs_15")),
                _pct(q.get("gain_opt_vs_15")),
            ]
        )
    return rows


def _detection_html(t: pd.DataFrame) -> str:
    d = t[(t["section"] == "detection") & (t["scope"] == "campaign")]
    if d.empty:
        return '<p class="note">No classified curves with a fit: no detection figures.</p>'
    q = d.set_index("quantity")["value"]
    thr = q.get("threshold")
    if thr is None or not np.isfinite(float(thr)):
        return ('<p class="note">The detector cannot be calibrated: the classified curves '
                f"({_fmt(d['n'].max(), '{:.0f}')}) are not of both kinds, low and not low "
                "(a threshold needs both).</p>")
    conf = _html_table(
        ["", "called low", "called not low"],
        [
            ["class low", _fmt(q.get("true_low"), "{:.0f}"), _fmt(q.get("missed_low"), "{:.0f}")],
            ["not low", _fmt(q.get("false_low"), "{:.0f}"), _fmt(q.get("true_not_low"), "{:.0f}")],
        ],
    )
    per_class = t[(t["section"] == "detection") & (t["scope"] == "class")]
    pc = [
        [html.escape(str(r.id)), _fmt(r.value), f"{_fmt(r.q25)} .. {_fmt(r.q75)}", str(int(r.n))]
        for r in per_class.itertuples()
    ]
    return (
        f"<p>Call a curve low where its COF at 1 % slip is below "
        f"<b>{_fmt(q.get('threshold'), '{:.4f}')}</b> (the threshold with the smallest "
        f"balanced error): miss rate {_rate(q.get('miss_rate'))}, false-alarm rate "
        f"{_rate(q.get('false_alarm_rate'))}, errors {_rate(q.get('error_rate'))} of "
        f"{_fmt(d['n'].max(), '{:.0f}')} curves; AUC {_fmt(q.get('auc'))}.</p>"
        + conf
        + _html_table(["class", "median COF at 1 %", "quartiles", "curves"], pc)
        + f'<p class="note">{html.escape(str(d["note"].iloc[0]))}.</p>'
    )


def _temperature_html(t: pd.DataFrame) -> str:
    d = t[t["section"] == "temperature"]
    if d.empty:
        return '<p class="note">No Eyring or Maxwell-Eyring rheology: no temperature figures.</p>'
    rows = []
    for cid, g in d.groupby("id", sort=False):
        q = g.set_index("quantity")["value"]
        rows.append(
            [
                html.escape(str(cid)),
                _fmt(q.get("s0")),
                _pct(q.get("change_at_5c")),
                _pct(q.get("change_at_15c")),
                html.escape(str(g["note"].iloc[0])),
            ]
        )
    return _html_table(["rheology", "S0 (thermal)", "f_max at 5 °C", "f_max at 15 °C", "how"], rows)


def predictions_html(table: pd.DataFrame) -> str:
    """The report section of the predictions (an HTML fragment; texts escaped).

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`trispec.pipeline.predictions.predictions_table`.

    Returns
    -------
    str
        ``<section id="predictions">...</section>``.
    """
    t = table
    if t is None or t.empty:
        return (
            '<section id="predictions"><h2>Predictions for trains</h2>'
            '<p class="note">No predictions (no valid curves).</p></section>'
        )
    full = t[t["source"] == "full_size"]["note"]
    # the contact part of the note ("<contact>; <rheology at speed>")
    full_note = html.escape(str(full.iloc[0]).split("; ")[0]) if len(full) else "none inverted"
    return (
        '<section id="predictions"><h2>Predictions for trains</h2>'
        "<h3>Braking: wheel-slide protection at 15 % or 5 % slip (thesis 7.3.2.1)</h3>"
        '<p class="note">Median (quartiles) per class and for the campaign (per night in '
        "predictions.csv). Gain: "
        "|f(5 %)| / |f(15 %)| - 1 and |f_max| / |f(15 %)| - 1; the thesis claims 30-40 % "
        "for 5 %. measured_fit: Eq. 5.2 fits of the measured curves; measuring_wheel / "
        "full_size: the inverted rheology on the measuring wheel / the full-size wheel "
        f"({full_note}).</p>"
        + _html_table(
            [
                "source",
                "group",
                "curves",
                "f at 15 %",
                "f at 5 %",
                "f max",
                "gain 5 % vs 15 %",
                "gain optimum vs 15 %",
            ],
            _braking_rows(t),
        )
        + "<h3>Representative curves on the measuring and the full-size wheel "
        "(thesis 5.4.2.1)</h3>"
        + _html_table(
            [
                "curve",
                "source",
                "f max",
                "slip at f max [%]",
                "f at 15 %",
                "gain 5 %",
                "gain optimum",
            ],
            _representative_rows(t),
        )
        + "<h3>Low-friction detection at 1 % slip (thesis 7.3.2.2)</h3>"
        + _detection_html(t)
        + "<h3>Ambient temperature (thesis 7.2.2, Fig. 7.6)</h3>"
        + _temperature_html(t)
        + "</section>"
    )


def predictions_kml_folder(table: pd.DataFrame, classifier: pd.DataFrame) -> list[tuple]:
    """Placemarks of the predictions layer as plain data.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`trispec.pipeline.predictions.predictions_table`.
    classifier : pandas.DataFrame
        Contract B.1 (``curve_id``, ``lat``, ``lon``, ``friction_class``, ``valid``).

    Returns
    -------
    list of tuple
        ``(name, lon, lat, description, style)`` per valid curve with a position and a
        measured fit, in classifier order: ``name`` the curve id, ``description`` a
        plain-text summary (COF at 1, 5, 15 %, braking gain, detector call, and the
        full-size ``f_max`` where the curve was inverted), ``style`` a key of
        :data:`DETECTION_STYLES`.  Empty when the table has no detection threshold.
    """
    det = table[(table["section"] == "detection") & (table["quantity"] == "threshold")]
    if det.empty or not np.isfinite(float(det["value"].iloc[0])):
        return []
    thr = float(det["value"].iloc[0])
    cur = table[(table["section"] == "curve") & (table["scope"] == "curve")]
    val = cur.pivot_table(
        index=["id", "source"], columns="quantity", values="value", aggfunc="first"
    )
    # the pivot's rows as dicts, and the classifier's columns as lists, made once: the
    # same values as ``val.loc[(id, source)]`` and ``df[col].iloc[i]`` per curve
    rows = dict(zip(val.index, val.to_dict("records"), strict=True))
    df = classifier
    ok = np.array(valid_mask(df), bool) if "valid" in df else np.ones(len(df), bool)
    lat = pd.to_numeric(df.get("lat"), errors="coerce").to_numpy(float)
    lon = pd.to_numeric(df.get("lon"), errors="coerce").to_numpy(float)
    ok &= np.isfinite(lat) & np.isfinite(lon)
    cols = {}

    def column(name):   # a column as a list, made when first needed
        if name not in cols:
            cols[name] = df[name].tolist()
        return cols[name]

    out = []
    for i in np.nonzero(ok)[0].tolist():
        cid = str(column("curve_id")[i])
        m = rows.get((cid, "measured_fit"))
        if m is None:
            continue
        f1 = float(m["f_at_1_pct"])
        called = f1 < thr
        classes = column("friction_class")
        is_low = str(classes[i]) == "low"
        style = (
            ("true_low" if is_low else "false_low")
            if called
            else ("missed_low" if is_low else "true_not_low")
        )
        lines = [
            f"class {classes[i]}; detector (COF at 1 % < {thr:.4f}): "
            + ("low" if called else "not low"),
            f"COF at 1 / 5 / 15 %: {f1:.3f} / {float(m['f_at_5_pct']):.3f} / "
            f"{float(m['f_at_15_pct']):.3f}",
            f"braking gain of WSP at 5 % instead of 15 %: {100 * float(m['gain_5_vs_15']):+.0f} %",
        ]
        fs = rows.get((cid, "full_size"))
        if fs is not None:
            lines.append(
                f"full-size wheel: f_max {float(fs['f_max']):.3f} at "
                f"{float(fs['slip_at_f_max_pct']):.2f} %, f at 15 % {float(fs['f_at_15_pct']):.3f}"
            )
        out.append((cid, float(lon[i]), float(lat[i]), "\n".join(lines), style))
    return out


def predictions_kml_layer(table: pd.DataFrame, classifier: pd.DataFrame, *, visible=False):
    """The predictions as a ``trispec.reports.kmz.KmlLayer`` (``write_kmz(extra_layers=...)``).

    Parameters
    ----------
    table, classifier : pandas.DataFrame
        As :func:`predictions_kml_folder`.
    visible : bool
        Folder shown when the file opens (default hidden: the class layer is the main one).

    Returns
    -------
    trispec.reports.kmz.KmlLayer
        Folder "predictions: low-friction detector at 1 % slip", one point per
        placemark of :func:`predictions_kml_folder`, coloured by
        :data:`DETECTION_STYLES`, the summary as escaped HTML and as ExtendedData.
    """
    from .kmz import KmlLayer, KmlPoint

    det = table[(table["section"] == "detection") & (table["quantity"] == "threshold")]
    thr = float(det["value"].iloc[0]) if len(det) else float("nan")
    points = tuple(
        KmlPoint(
            name=str(int(str(name).rsplit("/", 1)[-1])) if str(name).rsplit("/", 1)[-1].isdigit()
            else str(name),  # the cycle number as label (short), the curve id in the data
            lon=lon,
            lat=lat,
            description="<br/>".join(html.escape(x) for x in desc.split("\n")),
            snippet=style.replace("_", " "),
            colour=DETECTION_STYLES[style],
            data=(("curve", name), ("detector", style),
                  *(("line", x) for x in desc.split("\n"))),
        )
        for name, lon, lat, desc, style in predictions_kml_folder(table, classifier)
    )
    return KmlLayer(
        name="predictions: low-friction detector at 1 % slip",
        points=points,
        description=html.escape(
            (f"A curve is called low where its COF at 1 % slip is below {thr:.4f} (thesis "
             "7.3.2.2). Red: low, detected; orange: low, missed; magenta: called low, is "
             "not; green: not low. "
             if np.isfinite(thr) else
             "No low curves, or no curves that are not low: the low-friction detector "
             "at 1 % slip (thesis 7.3.2.2) cannot be calibrated on this campaign. ")
            + "Braking gain of a WSP at 5 % instead of 15 % in each balloon (7.3.2.1)."
        ),
        visible=visible,
    )
