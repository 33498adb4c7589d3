"""Outputs of the spectral friction prediction (``trispec-process spectra predict``).

* ``OUT/spectral_friction.csv``: one row per spectral frame of the model's first
  camera (also while the wheel is up and between cycles): UTC, night, run, frame,
  lat/lon (WGS84, interpolated from the GPS fixes; empty in fix gaps > 5 s),
  predicted class, its probabilities, the predicted ``cof_half_slip``, and where the
  frame lies inside a valid measured curve, that curve's class and id.
* ``OUT/spectral.kmz``: the track as line segments coloured by the predicted class
  (one segment per run of equal class, at most one point per 0.2 s), one folder per
  night and run; the colours are those of Table 5.3 in the campaign KMZ (low red,
  medium orange, high green), grey where no prediction exists.
* :func:`spectral_html`: a report section (HTML fragment) with measured against
  predicted classes along each run, drawn by matplotlib into an embedded PNG.

Written atomically; nothing is written into the campaign.
"""

from __future__ import annotations

import base64
import html
import io
import zipfile
from xml.sax.saxutils import escape

import numpy as np
import pandas as pd

from ..atomic import atomic_open, atomic_write_bytes
from ..pipeline.spectral import CLASSES
from .csvsafe import neutralise

__all__ = ["CSV_COLUMNS", "spectral_html", "write_spectral_csv", "write_spectral_kmz"]

CSV_COLUMNS = ["utc", "night", "run", "camera", "frame", "lat", "lon", "predicted_class",
               "p_low", "p_medium", "p_high", "cof_half_slip_pred", "measured_class",
               "curve_id"]
#: KML colours (aabbggrr) per predicted class; "" = no prediction.
KML_COLOUR = {"low": "ff2020e0", "medium": "ff10a0f0", "high": "ff30b030", "": "ff909090"}
_RGB = {"low": "#e02020", "medium": "#f0a010", "high": "#30b030"}


def write_spectral_csv(path, pred: pd.DataFrame) -> None:
    """Write ``spectral_friction.csv`` (columns :data:`CSV_COLUMNS`), atomically."""
    df = pred.reindex(columns=CSV_COLUMNS)
    with atomic_open(path, "w", newline="") as fh:
        neutralise(df).to_csv(fh, index=False, lineterminator="\n", float_format="%.6g")


def _segments(df: pd.DataFrame, min_dt_ns: int = 200_000_000):
    """(class, [(lon, lat), ...]) runs of equal predicted class with positions."""
    t = df["utc_ns"].to_numpy()
    ok = df["lat"].notna().to_numpy() & df["lon"].notna().to_numpy()
    keep = np.zeros(len(df), bool)
    if ok.any():
        bucket = (t - t[0]) // min_dt_ns
        first = np.r_[True, bucket[1:] != bucket[:-1]]
        keep = first & ok
    sub = df[keep]
    cls = sub["predicted_class"].fillna("").astype(str).to_numpy()
    lon, lat = sub["lon"].to_numpy(), sub["lat"].to_numpy()
    out = []
    if len(sub) == 0:
        return out
    change = np.r_[0, np.nonzero(cls[1:] != cls[:-1])[0] + 1, len(sub)]
    for a, b in zip(change[:-1], change[1:], strict=True):
        pts = list(zip(lon[a:min(b + 1, len(sub))], lat[a:min(b + 1, len(sub))], strict=True))
        if len(pts) >= 2:
            out.append((cls[a], pts))
    return out


def build_spectral_kml(pred: pd.DataFrame, model_note: str = "") -> str:
    """The KML document of :func:`write_spectral_kmz`."""
    parts = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<kml xmlns="http://www.opengis.net/kml/2.2"><Document>',
             "<name>TriSpec spectral friction (predicted)</name>",
             f"<description>{escape(model_note)}</description>"]
    for c, col in KML_COLOUR.items():
        parts.append(f'<Style id="c_{c or "none"}"><LineStyle><color>{col}</color>'
                     "<width>5</width></LineStyle></Style>")
    for night, nd in pred.groupby("night", sort=True):
        parts.append(f"<Folder><name>{escape(str(night))}</name>")
        for run, rd in nd.groupby("run", sort=True):
            parts.append(f"<Folder><name>{escape(str(run))}</name>")
            for c, pts in _segments(rd.sort_values("utc_ns")):
                coords = " ".join(f"{x:.7f},{y:.7f},0" for x, y in pts)
                parts.append(f"<Placemark><name>{escape(c or 'no prediction')}</name>"
                             f"<styleUrl>#c_{c or 'none'}</styleUrl><LineString>"
                             f"<tessellate>1</tessellate><coordinates>{coords}</coordinates>"
                             "</LineString></Placemark>")
            parts.append("</Folder>")
        parts.append("</Folder>")
    parts.append("</Document></kml>")
    return "\n".join(parts) + "\n"


def write_spectral_kmz(path, pred: pd.DataFrame, model_note: str = "") -> None:
    """Write ``spectral.kmz`` (``doc.kml`` inside a zip), atomically."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        info = zipfile.ZipInfo("doc.kml", date_time=(2000, 1, 1, 0, 0, 0))
        info.compress_type = zipfile.ZIP_DEFLATED
        z.writestr(info, build_spectral_kml(pred, model_note))
    atomic_write_bytes(path, buf.getvalue())


def _prepare(pred: pd.DataFrame) -> pd.DataFrame:
    """Accept the predict frame or ``spectral_friction.csv`` as read by pandas."""
    d = pred.copy()
    if "utc_ns" not in d.columns:
        t = pd.to_datetime(d["utc"], utc=True, format="ISO8601")
        d["utc_ns"] = t.dt.as_unit("ns").astype("int64")  # pandas may parse to us
    for c in ("predicted_class", "measured_class"):
        d[c] = d[c].fillna("").astype(str)
    d["night"] = d["night"].astype(str)
    d["run"] = d["run"].astype(str)
    return d


def _figure_png(pred: pd.DataFrame, max_runs: int = 6) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = list(pred.groupby(["night", "run"], sort=True))[:max_runs]
    fig, axes = plt.subplots(len(runs), 1, figsize=(9, 1.9 * len(runs) + 0.4), squeeze=False)
    ylev = {c: i for i, c in enumerate(CLASSES)}
    for ax, ((night, run), d) in zip(axes[:, 0], runs, strict=True):
        t = (d["utc_ns"].to_numpy() - d["utc_ns"].min()) / 1e9
        for c in CLASSES:
            ax.fill_between(t, ylev[c] - 0.4, ylev[c] - 0.4 + 0.8 * d[f"p_{c}"].fillna(0),
                            step="mid", color=_RGB[c], alpha=0.35, lw=0)
        pc = d["predicted_class"].map(ylev)  # "" (no prediction) maps to NaN: not drawn
        ax.plot(t, pc, ".", ms=2, color="k", label="predicted")
        mc = d["measured_class"].map(ylev)
        ax.plot(t, mc, "s", ms=3, mfc="none", mew=0.6, color="tab:blue",
                label="measured (valid curve)")
        ax.set_yticks(range(len(CLASSES)), CLASSES)
        ax.set_ylim(-0.6, len(CLASSES) - 0.4)
        ax.set_title(f"{night} / {run}", fontsize=9)
        ax.set_xlabel("time since the first frame [s]", fontsize=8)
        ax.tick_params(labelsize=8)
    axes[0, 0].legend(loc="upper right", fontsize=7, ncol=2)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    plt.close(fig)
    return buf.getvalue()


def spectral_html(pred: pd.DataFrame, evaluation: dict | None = None,
                  provenance: dict | None = None) -> str:
    """Report section: measured vs predicted friction class along the track.

    Parameters
    ----------
    pred : pandas.DataFrame
        What :func:`trispec.pipeline.spectral.predict_campaign` returns, or
        ``spectral_friction.csv`` read back with pandas (``utc`` instead of
        ``utc_ns``; empty cells as NaN are accepted).  The figure shows at most 6
        runs.
    evaluation, provenance : dict or None
        The model's grouped cross-validation scores and origin (shown as a table).

    Returns
    -------
    str
        An HTML fragment (``<section>``) with an embedded PNG (data URI).
    """
    pred = _prepare(pred)
    png = base64.b64encode(_figure_png(pred)).decode("ascii") if len(pred) else ""
    inside = pred["measured_class"] != ""
    agree = (pred.loc[inside, "measured_class"] == pred.loc[inside, "predicted_class"])
    rows = [("frames predicted", f"{int(pred['predicted_class'].astype(str).ne('').sum())}"
             f" of {len(pred)}"),
            ("frames inside valid curves: same class as measured",
             f"{agree.mean():.1%} of {int(inside.sum())}" if inside.any() else "none")]
    ev = evaluation or {}
    if ev.get("possible"):
        rows += [("grouped CV balanced accuracy (model)", f"{ev['balanced_accuracy']:.3f}"),
                 ("majority-class baseline",
                  f"{ev['baseline_majority']['balanced_accuracy']:.3f}"),
                 ("class-prior baseline (expected)",
                  f"{ev['baseline_prior']['expected_balanced_accuracy']:.3f}"),
                 ("Brier score (model / prior)",
                  f"{ev['brier']:.3f} / {ev['baseline_prior']['brier']:.3f}"),
                 ("permutation p-value", f"{ev['permutation']['p_value']}"),
                 ("at chance level", "yes" if ev.get("chance_level") else "no")]
    elif ev:
        rows.append(("grouped CV", html.escape(str(ev.get("reason", "not possible")))))
    if provenance:
        rows.append(("trained on", html.escape(", ".join(provenance.get("campaigns", [])))))
    table = "".join(f"<tr><th>{html.escape(a)}</th><td>{b}</td></tr>" for a, b in rows)
    img = (f'<img alt="measured and predicted friction class along each run" '
           f'src="data:image/png;base64,{png}">') if png else ""
    return ('<section class="spectral"><h2>Friction from the spectral cameras</h2>'
            "<p>Predicted class per spectral frame (dots; shaded bands: probabilities) "
            "and the measured class of the valid curves (squares). The model was trained "
            "on measured curves; its grouped cross-validation scores measure how well "
            "the spectra separate the classes on the training nights.</p>"
            f"<table>{table}</table>{img}</section>")
