"""The statistics report: ``OUT/report/index.html`` and one page per night.

Each page is one self-contained HTML file (the plots are embedded as PNG data URIs;
the same PNG files are written to ``OUT/report/img/``) with, for the curves of the
campaign or of the night (thesis 5.4.7):

1. a summary (runs, cycles, valid curves, failed runs);
2. Fig. 5.24: the probability density of ``cof_half_slip`` in 50 classes of 0.01,
   coloured by friction class, with the Botev density over it; Table 5.3;
3. Fig. 5.25: the class shares per night (and track);
4. Figs. 5.28-5.32: the 1D densities of the key points of Fig. 5.27, for all valid
   curves and per class, and the 2D densities of ``cof_max`` against
   ``slip_at_cof_max`` and of ``cof_09max`` against the initial slope;
5. Fig. 5.49 and Tables 5.4/5.5: the representative curves;
6. the rheology table, when ``OUT/rheology.csv`` exists;
7. the rejected curves, counted by reason code (with the code's meaning) and listed
   with links to their pictures;
8. a map of the curves by class drawn from their positions and the GPS tracks (no web
   tiles: the report works offline), the runs table and the curves table with links
   to each curve's picture, TSV and clip, links to the campaign files (KMZ, KML,
   CSVs), and the sections that other stages add (``extra_sections``);
9. on every page a provenance footer: software version, configuration (digest and
   the full settings), the dates of the data, a link to ``provenance.json``.

Densities are drawn only where the sample supports them: a 1D density line needs
:data:`MIN_N_1D` curves, 2D contours :data:`MIN_N_2D`; below that the curves are shown
as points with a note saying why there is no density.  Links go only to files that
exist (the path columns of :func:`trispec.reports.classifier.with_output_paths`), so
``--skip pictures`` or ``--skip clips`` leave no dead link.  Headers show names with
units (:func:`column_label`), not raw column names.

The numbers come from :mod:`trispec.pipeline.stats`, :mod:`trispec.pipeline.kde`
and :mod:`trispec.pipeline.representative`; this module only draws and lays out.
The files are byte-identical for the same inputs (no wall-clock dates: the footer gives
the dates of the data, and the generation date only when ``SOURCE_DATE_EPOCH`` is set,
the reproducible-builds convention; PNGs without the ``Software`` tag).
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..model.empirical import lognormal_traction
from ..pipeline.kde import KDEInputError, kde1d, kde2d
from ..pipeline.reasons import REASONS
from ..pipeline.results import Statistics
from ..pipeline.stats import (
    CLASSES,
    HIGH_LIMIT,
    LOW_LIMIT,
    class_shares,
    class_table,
    cof_histogram,
    valid_mask,
)
from .style import CLASS_COLOURS
from ..atomic import atomic_write_bytes, atomic_write_text

__all__ = ["KEY_POINTS", "MIN_N_1D", "MIN_N_2D", "build_page", "column_label", "write_report"]

#: Fewest curves for a 1D density line (of all curves or of one class).  Botev's
#: estimator takes its bandwidth from the data; with 4 curves it returns a nearly flat
#: line that reads as a result (issue 17), and on the 10 valid curves of sample_data
#: still a line flatter than the spread of the points; with 20 the mode sits where the
#: points are.  Below that the curves are drawn as points (a strip per class), with a
#: note.
MIN_N_1D = 20
#: Fewest curves for 2D density contours.  A surface needs more points than a line:
#: with 5-7 curves the 2D estimate drew saddles whose darkest corner held no curve
#: (issue 17); 30 is where, on the simulated campaigns, every contour maximum lies
#: within one bandwidth of a curve.  Below it: the points only, with a note.
MIN_N_2D = 30
#: Key rheology columns shown first (the rest behind a details element).
RHEOLOGY_KEY = ("kind", "curve_id", "friction_class", "model", "speed_kmh", "normal_load_n",
                "rms", "n_points", "converged")

#: Column -> label with unit, for table headers.
COLUMN_LABELS = {
    "friction_class": "class", "measured_class": "class of its COF", "cof_range": "COF range",
    "count": "curves", "percentage": "share [%]", "n_valid": "valid curves",
    "n_cycles": "cycles", "cof_half_slip": "COF at half max slip [-]",
    "slip_max_pct": "max slip [%]", "train_speed_kmh": "train speed [km/h]",
    "normal_force_n": "normal force [N]", "start_utc": "start (UTC)", "curve_id": "curve",
    "reject_reason": "reject reason", "cof_max": "max COF [-]",
    "slip_at_cof_max": "slip at max COF [%]", "cof_09max": "0.9 max COF [-]",
    "slip_at_cof_09max": "slip at 0.9 max COF [%]", "cof_15": "COF at 15 % slip [-]",
    "slope_15": "slope at 15 % slip [1/%]", "initial_slope": "initial slope [1/%]",
    "n_curves": "curves", "a": "a [-]", "b": "b [-]", "c": "c [-]",
    "a_keypoints": "a from key points [-]", "b_keypoints": "b from key points [-]",
    "c_keypoints": "c from key points [-]", "speed_kmh": "speed [km/h]",
    "normal_load_n": "normal load [N]", "rms": "rms [COF]", "n_points": "points",
    "s_ep_pct": "slip at Eyring point [%]", "inlet_temperature_c": "inlet temperature [degC]",
    "position_source": "position source", "n": "curves",
}
_UNIT_SUFFIXES = (("_pa_s", "Pa s"), ("_pct", "%"), ("_kmh", "km/h"), ("_pa", "Pa"),
                  ("_n", "N"), ("_m", "m"), ("_s", "s"), ("_c", "degC"), ("_deg", "deg"))


def column_label(col: str) -> str:
    """The header of a column: :data:`COLUMN_LABELS`, else the name in words with the
    unit of its suffix (``eyring_stress_pa`` -> ``eyring stress [Pa]``,
    ``pct_low`` -> ``low [%]``).
    """
    col = str(col)
    if col in COLUMN_LABELS:
        return COLUMN_LABELS[col]
    if col.startswith("pct_"):
        return f"{col[4:]} [%]"
    if col.startswith("count_"):
        return f"{col[6:]} (curves)"
    for suf, unit in _UNIT_SUFFIXES:
        if col.endswith(suf) and len(col) > len(suf):
            return f"{col[:-len(suf)].replace('_', ' ')} [{unit}]"
    return col.replace("_", " ")

#: Key points of Fig. 5.27: (column, label, unit).
KEY_POINTS = (
    ("cof_max", "maximum COF", "-"),
    ("slip_at_cof_max", "slip at maximum COF", "%"),
    ("cof_09max", "0.9 of maximum COF", "-"),
    ("slip_at_cof_09max", "slip at 0.9 maximum COF", "%"),
    ("cof_15", "COF at 15 % slip", "-"),
    ("slope_15", "slope at 15 % slip", "1/%"),
    ("initial_slope", "initial slope", "1/%"),
)
_PNG_META = {"Software": None}
_CSS = """
body{font-family:sans-serif;margin:1.5em auto;max-width:1100px;color:#222}
h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0;font-size:.9em}
td,th{border:1px solid #ccc;padding:.2em .5em;text-align:right}
footer{margin-top:2em;border-top:1px solid #ccc;color:#555;font-size:.85em}
details{margin:.5em 0}.scroll{overflow-x:auto}
th{background:#f2f2f2}td:first-child,th:first-child{text-align:left}
img{max-width:100%}.note{color:#666;font-size:.9em}
""" + "".join(f".{k}{{color:{v}}}" for k, v in CLASS_COLOURS.items()) + """
nav a{margin-right:1em}
.warn{color:#a30000}ul.warn li{margin:.3em 0}
"""


def _valid(df: pd.DataFrame) -> pd.DataFrame:
    return df[valid_mask(df)]


def _fig(w=7.5, h=4.0):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata=_PNG_META)
    return buf.getvalue()


def _num(s) -> np.ndarray:
    a = pd.to_numeric(s, errors="coerce").to_numpy(dtype=float)
    return a[np.isfinite(a)]


def _kde_line(ax, x, colour, label, low=None, high=None, lw=1.6):
    if len(x) < MIN_N_1D:
        return False
    try:
        k = kde1d(x, n=2 ** 10, low=low, high=high)
    except (KDEInputError, ValueError):
        return False
    ax.plot(k.grid, k.density, color=colour, lw=lw, label=label)
    if label == "all":  # the curves themselves as a rug under the density
        ax.plot(x, np.zeros_like(x), "|", color=colour, ms=6, alpha=0.5)
    return True


def plot_cof_density(df: pd.DataFrame) -> bytes:
    """Fig. 5.24: density of ``cof_half_slip`` per class of 0.01 and the Botev density."""
    fig = _fig()
    ax = fig.add_subplot(111)
    valid = _valid(df)
    hist = cof_histogram(df)
    dens = hist["density"].fillna(0).to_numpy()
    ax.bar(hist["bin_low"], dens, width=0.01, align="edge",
           color=[CLASS_COLOURS[c] for c in hist["friction_class"]], alpha=0.75,
           edgecolor="white", lw=0.3)
    x = _num(valid["cof_half_slip"])
    if not _kde_line(ax, x, "k", "Botev density", low=0.0, high=0.5) and len(x):
        ax.plot(x, np.zeros_like(x), "|", color="k", ms=10, label=f"curves (n={len(x)})")
        ax.text(0.99, 0.97, f"no density line: fewer than {MIN_N_1D} curves",
                transform=ax.transAxes, ha="right", va="top", fontsize=8, color="0.3")
    for cut in (LOW_LIMIT, HIGH_LIMIT):
        ax.axvline(cut, color="0.4", ls="--", lw=0.8)
    ax.set_xlim(0, 0.5)
    ax.set_xlabel("COF at half of the maximum slip [-]")
    ax.set_ylabel("probability density [1/COF]")
    ax.set_title(f"Fig. 5.24: {len(x)} valid curves, classes of 0.01")
    from matplotlib.patches import Patch

    handles = [Patch(color=CLASS_COLOURS[c], label=c) for c in CLASSES]
    ax.legend(handles=handles + ax.get_lines()[:1], fontsize=8)
    fig.subplots_adjust(left=0.09, right=0.98, top=0.9, bottom=0.13)
    return _png(fig)


def plot_class_shares(df: pd.DataFrame) -> bytes | None:
    """Fig. 5.25: stacked class shares per night (and track)."""
    shares = class_shares(df)
    if shares.empty:
        return None
    by = [c for c in shares.columns if c in ("night", "track")]
    labels = [" / ".join(str(v) for v in row if str(v)) for row in shares[by].itertuples(
        index=False)]
    fig = _fig(7.5, 0.6 + 0.45 * max(len(labels), 3))
    ax = fig.add_subplot(111)
    left = np.zeros(len(shares))
    y = np.arange(len(shares))
    for c in CLASSES:
        v = shares[f"pct_{c}"].to_numpy(dtype=float)
        ax.barh(y, v, left=left, color=CLASS_COLOURS[c], label=c)
        left += v
    ax.set_yticks(y, [f"{lab} (n={n})" for lab, n in zip(labels, shares["n_valid"],
                                                          strict=True)], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlim(0, 100)
    ax.set_xlabel("share of the valid curves [%]")
    ax.set_title("Fig. 5.25: friction classes per night")
    ax.legend(fontsize=8, loc="lower right")
    fig.subplots_adjust(left=0.38, right=0.97, top=1 - 0.45 / fig.get_figheight(),
                        bottom=0.5 / fig.get_figheight())
    return _png(fig)


def plot_keypoint_densities(df: pd.DataFrame) -> bytes | None:
    """Figs. 5.28-5.32: 1D densities of the key points, all curves and per class."""
    valid = _valid(df)
    cols = [k for k in KEY_POINTS if k[0] in valid.columns and len(_num(valid[k[0]])) >= 1]
    if not cols:
        return None
    n = len(cols)
    ncol = 2
    nrow = math.ceil(n / ncol)
    fig = _fig(7.5, 2.2 * nrow)
    for i, (col, label, unit) in enumerate(cols):
        ax = fig.add_subplot(nrow, ncol, i + 1)
        xs = _num(valid[col])
        if len(xs) < MIN_N_1D:  # points only: one strip per class
            for k, c in enumerate(CLASSES):
                sub = _num(valid.loc[valid["friction_class"] == c, col])
                ax.plot(sub, np.full(len(sub), k), "o", ms=4, mec="k", mew=0.3,
                        color=CLASS_COLOURS[c])
            ax.set_yticks(range(len(CLASSES)), CLASSES, fontsize=7)
            ax.set_ylim(-0.6, len(CLASSES) - 0.4)
            ax.set_title(f"n={len(xs)} < {MIN_N_1D}: points, no density", fontsize=7,
                         color="0.3")
        else:
            _kde_line(ax, xs, "k", "all", lw=1.8)
            for c in CLASSES:
                sub = _num(valid.loc[valid["friction_class"] == c, col])
                # fewer than MIN_N_1D: no line for the class, the rug shows its curves
                if not _kde_line(ax, sub, CLASS_COLOURS[c], c, lw=1.0) and len(sub):
                    ax.plot(sub, np.zeros_like(sub), "|", color=CLASS_COLOURS[c], ms=9)
        ax.set_xlabel(f"{label} [{unit}]", fontsize=8)
        ax.tick_params(labelsize=7)
        if i == 0 and ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.suptitle(f"Key points (Figs. 5.28-5.32): densities where a class has at least "
                 f"{MIN_N_1D} curves, else its curves as ticks or points", fontsize=9)
    fig.subplots_adjust(left=0.08, right=0.98, top=1 - 0.4 / fig.get_figheight(),
                        bottom=0.45 / fig.get_figheight(), hspace=0.55, wspace=0.22)
    return _png(fig)


def plot_keypoint_2d(df: pd.DataFrame, x: str, y: str, xlabel: str, ylabel: str,
                     log_x: bool = False) -> bytes | None:
    """2D Botev density of two key points with the curves as dots, coloured by class."""
    valid = _valid(df)
    if x not in valid or y not in valid:
        return None
    xs = pd.to_numeric(valid[x], errors="coerce").to_numpy(float)
    ys = pd.to_numeric(valid[y], errors="coerce").to_numpy(float)
    if log_x:
        with np.errstate(divide="ignore", invalid="ignore"):
            xs = np.log(xs)
    ok = np.isfinite(xs) & np.isfinite(ys)
    if ok.sum() < 1:
        return None
    fig = _fig(5.5, 4.2)
    ax = fig.add_subplot(111)
    if ok.sum() >= MIN_N_2D:
        try:
            k = kde2d(np.column_stack([xs[ok], ys[ok]]), n=2 ** 7)
            ax.contourf(k.x_grid, k.y_grid, k.density, levels=12, cmap="Greys", alpha=0.75)
        except (KDEInputError, ValueError):
            pass
    else:
        ax.set_title(f"{int(ok.sum())} curves < {MIN_N_2D}: points only, no density",
                     fontsize=8, color="0.3")
    cls = valid["friction_class"].to_numpy()[ok]
    for c in CLASSES:
        m = cls == c
        if m.any():
            ax.plot(xs[ok][m], ys[ok][m], "o", ms=4, mec="k", mew=0.4,
                    color=CLASS_COLOURS[c], label=c)
    ax.set_xlabel(("ln " if log_x else "") + xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    fig.subplots_adjust(left=0.13, right=0.97, top=0.96, bottom=0.12)
    return _png(fig)


def plot_keypoint_2d_per_class(df: pd.DataFrame, x: str = "slip_at_cof_max",
                               y: str = "cof_max") -> bytes | None:
    """The 2D density of two key points per friction class (one panel per class)."""
    valid = _valid(df)
    if x not in valid or y not in valid:
        return None
    panels = []
    for c in reversed(CLASSES):
        sub = valid[valid["friction_class"] == c]
        xs = pd.to_numeric(sub[x], errors="coerce").to_numpy(float)
        ys = pd.to_numeric(sub[y], errors="coerce").to_numpy(float)
        ok = np.isfinite(xs) & np.isfinite(ys)
        if ok.sum() >= MIN_N_2D:
            panels.append((c, xs[ok], ys[ok]))
    if not panels:
        return None
    fig = _fig(7.5, 2.8)
    for i, (c, xs, ys) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), i + 1)
        try:
            k = kde2d(np.column_stack([xs, ys]), n=2 ** 7)
            ax.contour(k.x_grid, k.y_grid, k.density, levels=8, colors=CLASS_COLOURS[c],
                       linewidths=0.8)
        except (KDEInputError, ValueError):
            pass
        ax.plot(xs, ys, ".", ms=2.5, color="0.3")
        ax.set_title(f"{c} (n={len(xs)})", fontsize=9)
        ax.set_xlabel(x.replace("_", " ") + " [%]", fontsize=8)
        if i == 0:
            ax.set_ylabel(y.replace("_", " ") + " [-]", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.subplots_adjust(left=0.08, right=0.98, top=0.88, bottom=0.18, wspace=0.3)
    return _png(fig)


def plot_representatives(fits: pd.DataFrame) -> bytes | None:
    """Fig. 5.49: Eq. 5.2 of each representative curve (Table 5.5)."""
    if fits is None or fits.empty:
        return None
    fig = _fig(6.5, 4.0)
    ax = fig.add_subplot(111)
    s = np.linspace(0.01, 20, 400)
    styles = ("-", "--", ":", "-.")
    seen = {}
    for row in fits.itertuples(index=False):
        a, b, c = (getattr(row, f"{p}_keypoints", np.nan) for p in "abc")
        if not all(np.isfinite([a, b, c])):
            a, b, c = row.a, row.b, row.c
        k = seen.get(row.friction_class, 0)
        seen[row.friction_class] = k + 1
        ax.plot(s, lognormal_traction(s, a, b, c), styles[k % len(styles)],
                color=CLASS_COLOURS.get(row.friction_class, "k"),
                label=f"{row.representative} (n={row.n_curves})")
    ax.set_xlim(0, 20)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("slip S [%]")
    ax.set_ylabel("coefficient of friction [-]")
    ax.set_title("Fig. 5.49: representative traction curves (Eq. 5.2)")
    ax.legend(fontsize=8)
    fig.subplots_adjust(left=0.1, right=0.97, top=0.92, bottom=0.12)
    return _png(fig)


def _cell(v, float_fmt) -> str:
    if v is None or v is pd.NA:
        return ""
    if isinstance(v, (float, np.floating)):
        return "" if not np.isfinite(v) else float_fmt.format(v)
    return str(v)


def _table(df: pd.DataFrame, float_fmt="{:.4g}", max_rows=None, raw_html=()) -> str:
    """An HTML table with :func:`column_label` headers; ``raw_html``: columns whose
    cells are already HTML (links), the others are escaped.
    """
    if df is None or df.empty:
        return '<p class="note">none</p>'
    shown = df if max_rows is None else df.head(max_rows)
    head = "".join(f"<th>{html.escape(column_label(c))}</th>" for c in shown.columns)
    raw = [c in raw_html for c in shown.columns]
    body = []
    for row in shown.itertuples(index=False):
        cells = []
        for v, is_raw in zip(row, raw, strict=True):
            text = _cell(v, float_fmt)
            cells.append(f"<td>{text if is_raw else html.escape(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    more = ("" if max_rows is None or len(df) <= max_rows else
            f'<p class="note">{len(df) - max_rows} more rows in the CSV file.</p>')
    return f"<div class='scroll'><table><tr>{head}</tr>{''.join(body)}</table></div>{more}"


def _link(href: str, text: str) -> str:
    from urllib.parse import quote

    return f"<a href='{html.escape(quote(href, safe='/.~'), quote=True)}'>{html.escape(text)}</a>"


def curve_links(row, root: str = "..") -> str:
    """Links to the picture, TSV and clip of a curve that exist (path columns)."""
    out = []
    for col, text in (("picture_path", "picture"), ("tsv_path", "TSV"), ("clip_path", "clip")):
        rel = getattr(row, col, "") if not isinstance(row, dict) else row.get(col, "")
        if isinstance(rel, str) and rel:
            out.append(_link(f"{root}/{rel}", text))
    return " ".join(out)


def rheology_html(rheology: pd.DataFrame, max_rows: int = 200) -> str:
    """The rheology table, readable: the key columns and the parameters that any row
    fitted (value and standard error in one cell), the full table behind a details
    element.
    """
    if rheology is None or rheology.empty:
        return '<p class="note">none</p>'
    key = [c for c in RHEOLOGY_KEY if c in rheology.columns]
    params = [c[:-7] for c in rheology.columns if c.endswith("_status")
              and c[:-7] in rheology.columns
              and (rheology[c].astype(str) == "fitted").any()]
    if not params:  # no status columns: the numeric value columns
        params = [c for c in rheology.columns if c not in key and not c.endswith(("_se",
                  "_status")) and pd.api.types.is_numeric_dtype(rheology[c])]
    short = rheology[key].copy()
    for p in params:
        se = rheology.get(f"{p}_se")
        st = rheology.get(f"{p}_status")
        cells = []
        for i in range(len(rheology)):
            v = rheology[p].iloc[i]
            text = _cell(v, "{:.4g}")
            if text and se is not None and text and pd.notna(se.iloc[i]):
                text += f" ± {float(se.iloc[i]):.2g}"
            if text and st is not None and str(st.iloc[i]) not in ("fitted", "nan", ""):
                text += f" ({st.iloc[i]})"
            cells.append(text)
        short[p] = cells
    return (_table(short, max_rows=max_rows)
            + "<details><summary>all columns of rheology.csv (model choice, every "
              "parameter with its standard error and status)</summary>"
            + _table(rheology, max_rows=max_rows) + "</details>")


def plot_map(df: pd.DataFrame, tracks=None) -> bytes | None:
    """Map of the located curves by class over the GPS tracks, from the positions only
    (equirectangular with the local scale, no web tiles).
    """
    lat = pd.to_numeric(df.get("lat"), errors="coerce") if "lat" in df else None
    if lat is None or not lat.notna().any():
        return None
    lon = pd.to_numeric(df["lon"], errors="coerce")
    lat0 = float(np.nanmean(lat))
    fig = _fig(7.5, 5.0)
    ax = fig.add_subplot(111)
    for trk in (tracks or {}).values():
        t_lon, t_lat = np.asarray(trk["lon"], float), np.asarray(trk["lat"], float)
        ax.plot(t_lon, t_lat, "-", color="0.75", lw=1.0, zorder=1)
    valid = valid_mask(df)
    loc = lat.notna().to_numpy() & lon.notna().to_numpy()
    bad = loc & ~valid
    if bad.any():
        ax.plot(lon[bad], lat[bad], "x", color="0.45", ms=5, label=f"rejected ({bad.sum()})",
                zorder=2)
    for c in CLASSES:
        m = loc & valid & (df["friction_class"].astype(str) == c).to_numpy()
        if m.any():
            ax.plot(lon[m], lat[m], "o", ms=5, mec="k", mew=0.4, color=CLASS_COLOURS[c],
                    label=f"{c} ({m.sum()})", zorder=3)
    ax.set_aspect(1.0 / max(math.cos(math.radians(lat0)), 0.1))
    ax.set_xlabel("longitude [deg]")
    ax.set_ylabel("latitude [deg]")
    ax.set_title("Curves by friction class at their start position (grey: GPS tracks)",
                 fontsize=10)
    ax.ticklabel_format(useOffset=False)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=8, loc="best")
    fig.subplots_adjust(left=0.1, right=0.98, top=0.93, bottom=0.1)
    return _png(fig)


def runs_html(runs: pd.DataFrame, df: pd.DataFrame, out_dir=None, page_of=None) -> str:
    """One row per run: night (linked to its page), run, status, track, direction, cycles,
    valid curves per class, and the run's MCAP when it exists.
    """
    if runs is None or runs.empty:
        return '<p class="note">none</p>'
    rows = []
    for r in runs.itertuples(index=False):
        night, run = str(r.night), str(r.run)
        sub = df[(df["night"].astype(str) == night) & (df["run"].astype(str) == run)]
        v = sub[valid_mask(sub)]
        first = sub.iloc[0] if len(sub) else {}
        files = []
        if out_dir is not None and (Path(out_dir) / night / run / f"{run}.mcap").is_file():
            files.append(_link(f"../{night}/{run}/{run}.mcap", "MCAP"))
        rows.append({
            "night": _link(page_of(night), night) if page_of else html.escape(night),
            "run": html.escape(run), "status": html.escape(str(r.status)),
            "track": html.escape(str(first.get("track", "") if len(sub) else "")),
            "direction": html.escape(str(first.get("direction", "") if len(sub) else "")),
            "n_cycles": str(int(r.n_cycles)), "n_valid": str(int(r.n_valid)),
            **{f"count_{c}": str(int((v["friction_class"] == c).sum())) for c in CLASSES},
            "files": " ".join(files)})
    t = pd.DataFrame(rows)
    return _table(t, raw_html=tuple(t.columns))


#: Columns of the curves table: (column, format).
_CURVE_COLUMNS = (("start_utc", None), ("friction_class", None), ("cof_half_slip", "{:.3f}"),
                  ("slip_max_pct", "{:.1f}"), ("train_speed_kmh", "{:.0f}"),
                  ("normal_force_n", "{:.0f}"), ("cof_max", "{:.3f}"),
                  ("position_source", None))


def curves_html(df: pd.DataFrame, root: str = "..") -> str:
    """The valid curves with their key values and links to their files."""
    v = df[valid_mask(df)]
    if v.empty:
        return '<p class="note">no valid curves</p>'
    rows = []
    for r in v.itertuples(index=False):
        row = {"curve_id": html.escape(str(r.curve_id))}
        for col, fmt in _CURVE_COLUMNS:
            val = getattr(r, col, "")
            row[col] = html.escape(_cell(val, fmt) if fmt else ("" if pd.isna(val) else
                                                               str(val)))
        row["files"] = curve_links(r, root)
        rows.append(row)
    t = pd.DataFrame(rows)
    return _table(t, raw_html=tuple(t.columns))


def files_html(out_dir) -> str:
    """Links to the campaign files of OUT that exist."""
    if out_dir is None:
        return ""
    names = (("campaign.kmz", "Google Earth (pictures packed)"),
             ("campaign.kml", "KML (links the files beside it)"),
             ("classifier.csv", "one row per cycle"), ("runs.csv", "one row per run"),
             ("rheology.csv", "inverted layer parameters"),
             ("predictions.csv", "predictions for trains: full-size wheel, braking, "
                                 "low-friction detection, temperature"),
             ("spectral_friction.csv", "friction class predicted from the spectral "
                                       "cameras, per frame"),
             ("spectral.kmz", "the spectral prediction along the track"),
             ("provenance.json", "software, configuration, calibration per run"),
             ("class_table.csv", "Table 5.3"), ("class_shares.csv", "Fig. 5.25"))
    items = [f"<li>{_link('../' + n, n)}: {html.escape(d)}</li>" for n, d in names
             if (Path(out_dir) / n).is_file()]
    return "<ul>" + "".join(items) + "</ul>" if items else ""


def provenance_html(df: pd.DataFrame, config=None, out_dir=None) -> str:
    """The footer of every page: version, configuration, dates of the data."""
    import json
    import os

    from .. import __version__

    parts = [f"trispec-process {html.escape(__version__)}"]
    if len(df) and "start_utc" in df:
        days = pd.to_datetime(df["start_utc"], utc=True, errors="coerce").dropna()
        if len(days):
            parts.append(f"data {days.min():%Y-%m-%d %H:%M} .. {days.max():%Y-%m-%d %H:%M} UTC")
    epoch = os.environ.get("SOURCE_DATE_EPOCH", "")
    if epoch.isdigit():
        parts.append(f"generated {pd.Timestamp(int(epoch), unit='s', tz='UTC'):%Y-%m-%d} "
                     "(SOURCE_DATE_EPOCH)")
    cfg = ""
    if config is not None and hasattr(config, "as_dict"):
        from ..pipeline.results import config_digest

        text = json.dumps(config.as_dict(), indent=1, sort_keys=True, default=str)
        digest = config_digest(config)
        parts.append(f"configuration {digest}")
        cfg = (f"<details><summary>configuration {digest} (settings of this processing)"
               f"</summary><pre>{html.escape(text)}</pre></details>")
    link = ""
    if out_dir is not None and (Path(out_dir) / "provenance.json").is_file():
        link = " | " + _link("../provenance.json", "provenance.json") + \
            " (calibration, time base and warnings per run; processing times in manifest.json)"
    return "<footer><p>" + " | ".join(html.escape(p) for p in parts) + link + "</p>" + \
        cfg + "</footer>"


def rejected_by_reason(df: pd.DataFrame) -> pd.DataFrame:
    """Count of invalid curves per reject reason code (a curve counts under each code)."""
    inv = df[~valid_mask(df)]
    codes = inv["reject_reason"].fillna("").astype(str).str.split(";").explode()
    codes = codes[codes != ""]
    counts = codes.value_counts()
    order = [c for c in REASONS if c in counts.index] + sorted(set(counts.index) - set(REASONS))
    return pd.DataFrame({"reason": order, "curves": [int(counts[c]) for c in order],
                         "meaning": [REASONS.get(c, "") for c in order]})


def _img(name: str, png: bytes | None, alt: str) -> str:
    if png is None:
        return f'<p class="note">{html.escape(alt)}: not enough curves for this plot.</p>'
    data = base64.b64encode(png).decode()
    return (f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}"/>'
            f'<figcaption class="note">{html.escape(alt)} (img/{html.escape(name)}.png)'
            "</figcaption></figure>")


def build_page(df: pd.DataFrame, title: str, *, statistics,
               runs: pd.DataFrame | None = None, rheology: pd.DataFrame | None = None,
               nav: str = "", prefix: str = "",
               picture_root: str = "..", config=None, out_dir=None, tracks=None,
               extra_sections=(), page_of=None) -> tuple[str, dict[str, bytes]]:
    """One report page for the classifier rows ``df``.

    Parameters
    ----------
    df : pandas.DataFrame
        The classifier rows of the page (campaign or night).
    title : str
    statistics : trispec.pipeline.results.Statistics
        Their statistics and representative curves, computed once by
        :func:`trispec.pipeline.campaign.statistics`.
    runs, rheology : pandas.DataFrame, optional
        The page's rows of ``runs.csv`` and ``rheology.csv``.
    nav, prefix, picture_root : str
        Navigation HTML, file-stem prefix of the plots, link root of the pictures.
    config : trispec.pipeline.config.Config, optional
        For the provenance footer.
    out_dir : path-like, optional
        OUT, to link only the campaign files that exist.
    tracks : dict, optional
        ``(night, run) -> {"lat", "lon"}`` GPS tracks drawn under the map.
    extra_sections : sequence of (str, str)
        ``(title, html_fragment)`` appended before the footer (other stages' sections;
        a title of None adds no heading, for a fragment that has its own;
        the title is escaped, the fragment is taken as HTML).
    page_of : callable, optional
        ``night -> page file`` for the night links of the runs table.

    Returns
    -------
    html : str
        The self-contained page.
    pngs : dict of str to bytes
        The plots by file stem (``<prefix>cof_density`` ...), also embedded in the page.
    """
    valid = _valid(df)
    pngs: dict[str, bytes | None] = {
        f"{prefix}cof_density": plot_cof_density(df),
        f"{prefix}class_shares": plot_class_shares(df),
        f"{prefix}keypoints_1d": plot_keypoint_densities(df),
        f"{prefix}keypoints_2d_max": plot_keypoint_2d(df, "slip_at_cof_max", "cof_max",
                                                      "slip at maximum COF [%]",
                                                      "maximum COF [-]"),
        f"{prefix}keypoints_2d_slope": plot_keypoint_2d(df, "initial_slope", "cof_09max",
                                                        "initial slope [1/%]",
                                                        "0.9 maximum COF [-]", log_x=True),
        f"{prefix}keypoints_2d_classes": plot_keypoint_2d_per_class(df),
    }
    pngs[f"{prefix}map"] = plot_map(df, tracks)
    rep_kp, rep_fits = statistics.representative_keypoints, statistics.representative_fits
    pngs[f"{prefix}representative"] = plot_representatives(rep_fits)
    n_runs = "" if runs is None else (
        f"{len(runs)} runs ({int((runs['status'] != 'ok').sum())} failed), ")
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
             f"</title><style>{_CSS}</style></head><body>", nav,
             f"<h1>{html.escape(title)}</h1>",
             f"<p>{n_runs}{len(df)} detected cycles, <b>{len(valid)} valid curves</b>, "
             f"{len(df) - len(valid)} rejected.</p>"]
    files = files_html(out_dir)
    if files:
        parts += ["<h2>Files</h2>", files]
    parts += ["<h2>Map of the curves</h2>",
              _img(f"{prefix}map", pngs[f"{prefix}map"], "Map of the curves by class")]
    if runs is not None:
        parts += ["<h2>Runs</h2>", runs_html(runs, df, out_dir, page_of)]
    if runs is not None and (runs["status"] != "ok").any():
        bad = runs[runs["status"] != "ok"][["night", "run", "error"]]
        parts += ["<h2>Failed runs</h2>", _table(bad)]
    warned = (runs["warnings"].map(lambda x: isinstance(x, str) and x != "")
              if runs is not None and "warnings" in runs else None)
    if warned is not None and warned.any():
        w = runs[warned]
        items = "".join(
            f"<li><b>{html.escape(str(r.night))}/{html.escape(str(r.run))}</b><ul>"
            + "".join(f"<li>{html.escape(x)}</li>" for x in str(r.warnings).split(" | "))
            + "</ul></li>"
            for r in w.itertuples())
        parts += ["<h2 class='warn'>Warnings: runs that look wrong</h2>",
                  f"<ul class='warn'>{items}</ul>"]
    ct = statistics.class_table
    parts += ["<h2>Friction classes (Fig. 5.24, Table 5.3)</h2>",
              _img(f"{prefix}cof_density", pngs[f"{prefix}cof_density"], "Fig. 5.24"),
              _table(ct, "{:.1f}"),
              "<h2>Classes per night (Fig. 5.25)</h2>",
              _img(f"{prefix}class_shares", pngs[f"{prefix}class_shares"], "Fig. 5.25"),
              _table(class_shares(df), "{:.1f}"),
              "<h2>Key points (Figs. 5.27-5.32)</h2>",
              _img(f"{prefix}keypoints_1d", pngs[f"{prefix}keypoints_1d"],
                   "1D key-point densities"),
              _img(f"{prefix}keypoints_2d_max", pngs[f"{prefix}keypoints_2d_max"],
                   "2D density: maximum COF against its slip"),
              _img(f"{prefix}keypoints_2d_slope", pngs[f"{prefix}keypoints_2d_slope"],
                   "2D density: 0.9 maximum COF against ln initial slope"),
              _img(f"{prefix}keypoints_2d_classes", pngs[f"{prefix}keypoints_2d_classes"],
                   "2D densities per class: maximum COF against its slip")]
    kp_cols = [k[0] for k in KEY_POINTS if k[0] in valid.columns]
    if kp_cols and len(valid):
        summary = valid.groupby("friction_class")[kp_cols].median().reindex(
            [c for c in CLASSES if c in set(valid["friction_class"])])
        summary.insert(0, "n", valid["friction_class"].value_counts().reindex(summary.index))
        parts += ['<p class="note">Medians of the key points per class:</p>',
                  _table(summary.reset_index())]
    parts += ["<h2>Representative curves (Fig. 5.49, Tables 5.4, 5.5)</h2>",
              _img(f"{prefix}representative", pngs[f"{prefix}representative"], "Fig. 5.49")]
    if not rep_fits.empty:
        cols = [c for c in ("representative", "nights", "n_curves", "a", "b", "c",
                            "a_keypoints", "b_keypoints", "c_keypoints") if c in rep_fits]
        parts += [_table(rep_fits[cols])]
        if not rep_kp.empty:
            wide = rep_kp.pivot_table(index="parameter", columns="representative",
                                      values="value", sort=False)
            parts += ['<p class="note">Table 5.4: modes of the key points.</p>',
                      _table(wide.reset_index())]
    if rheology is not None:
        parts += ["<h2>Rheology (inverted layer parameters)</h2>",
                  '<p class="note">Key columns and the fitted parameters (value ± '
                  "standard error; status when not fitted); every column below.</p>",
                  rheology_html(rheology)]
    parts += ["<h2>Valid curves</h2>",
              "<details><summary>list of the valid curves with links to their picture, "
              f"TSV and clip ({len(valid)})</summary>", curves_html(df, picture_root),
              "</details>"]
    rej = rejected_by_reason(df)
    parts += ["<h2>Rejected curves</h2>", _table(rej)]
    inv = df[~valid_mask(df)]
    if not inv.empty:
        items = []
        for row in inv.itertuples(index=False):
            items.append(f"<tr><td>{html.escape(str(row.curve_id))}</td>"
                         f"<td>{html.escape(str(row.reject_reason))}</td>"
                         f"<td>{curve_links(row, picture_root)}</td></tr>")
        parts += ["<details><summary>list of the rejected curves</summary><table>"
                  "<tr><th>curve</th><th>reasons</th><th>files</th></tr>" + "".join(items)
                  + "</table></details>"]
    for title, fragment in extra_sections:  # no title: the fragment has its own heading
        parts += ([f"<h2>{html.escape(str(title))}</h2>"] if title else []) + [str(fragment)]
    parts += [provenance_html(df, config, out_dir), "</body></html>\n"]
    return "\n".join(parts), {k: v for k, v in pngs.items() if v is not None}


def _night_file(night: str) -> str:
    """``night_<night>.html``, unique per exact night name.

    A name that is already file-safe (letters, digits, ``-_.``) is used as it is; any
    other is sanitised and gets ``~`` and a short hash of the exact name, so that
    ``night a`` and ``night_a`` get pages of their own (``~`` is never in a safe name).
    """
    import hashlib

    night = str(night)
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in night)
    if safe != night:
        digest = hashlib.sha256(night.encode("utf-8", "surrogatepass")).hexdigest()[:10]
        safe = f"{safe}~{digest}"
    return f"night_{safe}.html"


def write_report(out_dir, result, progress=None, extra_sections=()) -> list[Path]:
    """Write ``OUT/report/index.html``, a page per night and the PNG plots.

    Parameters
    ----------
    out_dir : path-like
        The campaign output folder.
    result : trispec.pipeline.results.CampaignResult
        Reduced (``trispec.pipeline.campaign.reduce``): its ``classifier``,
        ``runs_table``, ``statistics``, ``night_statistics`` and ``rheology`` (if
        any) are shown, its ``config`` in the footer, the GPS tracks of its ``runs``
        under the map; nothing is read back from OUT (only whether a linked file
        exists).
    progress : callable, optional
        Progress hook ``progress(stage, done, total)`` (pages).
    extra_sections : sequence of (str, str)
        The extension point for other stages: each ``(title, html_fragment)`` is
        appended to ``index.html`` as a section (``<h2>title</h2>`` then the
        fragment, taken as HTML: escape data texts with :func:`html.escape`; embed
        pictures as data URIs or link files under OUT with paths relative to
        ``OUT/report``).

    Returns
    -------
    list of pathlib.Path
        The HTML pages written (index first).
    """
    from .classifier import with_output_paths

    out_dir = Path(out_dir)
    rep = out_dir / "report"
    classifier, runs, rheology = result.classifier, result.runs_table, result.rheology
    if not all(c in classifier.columns for c in ("picture_path", "tsv_path", "clip_path")):
        classifier = with_output_paths(classifier, out_dir)
    config = getattr(result, "config", None)
    tracks = {}
    for r in getattr(result, "runs", None) or []:
        sig = getattr(r, "signals", None)
        if isinstance(sig, dict) and "gps" in sig:
            tracks[(str(r.night), str(r.run))] = sig["gps"]
    nights = sorted(set(classifier["night"].astype(str))) if len(classifier) else []
    if runs is not None and len(runs):
        nights = sorted(set(nights) | set(runs["night"].astype(str)))
    hook = progress or (lambda *a: None)
    total = 1 + len(nights)
    hook("report", 0, total)
    links = " ".join(f"<a href='{_night_file(n)}'>{html.escape(n)}</a>" for n in nights)
    nav = f"<nav><a href='index.html'>campaign</a> {links}</nav>"
    page, pngs = build_page(classifier, "TriSpec campaign report", runs=runs,
                            rheology=rheology, nav=nav, prefix="campaign_",
                            statistics=result.statistics, config=config, out_dir=out_dir,
                            tracks=tracks, extra_sections=extra_sections,
                            page_of=_night_file)
    written = []
    for name, png in sorted(pngs.items()):
        atomic_write_bytes(rep / "img" / f"{name}.png", png)
    atomic_write_text(rep / "index.html", page)
    written.append(rep / "index.html")
    hook("report", 1, total)
    for i, night in enumerate(nights, 2):
        sub = classifier[classifier["night"].astype(str) == night]
        nruns = None if runs is None else runs[runs["night"].astype(str) == night]
        nrheo = None
        if rheology is not None and "night" in rheology.columns:
            nrheo = rheology[rheology["night"].astype(str) == night]
        elif rheology is not None and "curve_id" in rheology.columns:
            nrheo = rheology[rheology["curve_id"].astype(str).str.startswith(night + "/")]
        stats = result.night_statistics.get(night)
        if stats is None:  # a night whose runs all failed: no curves
            stats = _empty_statistics(sub)
        stem = _night_file(night)[:-5]
        page, pngs = build_page(sub, f"Night {night}", runs=nruns, rheology=nrheo, nav=nav,
                                prefix=f"{stem}_", statistics=stats, config=config,
                                out_dir=out_dir, page_of=_night_file,
                                tracks={k: v for k, v in tracks.items() if k[0] == night})
        for name, png in sorted(pngs.items()):
            atomic_write_bytes(rep / "img" / f"{name}.png", png)
        atomic_write_text(rep / _night_file(night), page)
        written.append(rep / _night_file(night))
        hook("report", i, total)
    return written


def _empty_statistics(df):
    e = pd.DataFrame()
    return Statistics(class_table(df), cof_histogram(df), e, e, e)
