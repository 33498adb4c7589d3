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
   with links to their pictures.

The numbers come from :mod:`trispec.pipeline.stats`, :mod:`trispec.pipeline.kde`
and :mod:`trispec.pipeline.representative`; this module only draws and lays out.
The files are byte-identical for the same inputs (no dates; PNGs without the
``Software`` tag).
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

__all__ = ["KEY_POINTS", "build_page", "write_report"]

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
    if len(x) >= 3:
        _kde_line(ax, x, "k", "Botev density", low=0.0, high=0.5)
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
    cols = [k for k in KEY_POINTS if k[0] in valid.columns and len(_num(valid[k[0]])) >= 3]
    if not cols:
        return None
    n = len(cols)
    ncol = 2
    nrow = math.ceil(n / ncol)
    fig = _fig(7.5, 2.2 * nrow)
    for i, (col, label, unit) in enumerate(cols):
        ax = fig.add_subplot(nrow, ncol, i + 1)
        _kde_line(ax, _num(valid[col]), "k", "all", lw=1.8)
        for c in CLASSES:
            sub = _num(valid.loc[valid["friction_class"] == c, col])
            if len(sub) >= 5:  # fewer: a density says nothing, the rug shows them
                _kde_line(ax, sub, CLASS_COLOURS[c], c, lw=1.0)
        ax.set_xlabel(f"{label} [{unit}]", fontsize=8)
        ax.tick_params(labelsize=7)
        if i == 0:
            ax.legend(fontsize=7)
    fig.suptitle("Key-point densities (Figs. 5.28-5.32)", fontsize=10)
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
    if ok.sum() < 5:
        return None
    fig = _fig(5.5, 4.2)
    ax = fig.add_subplot(111)
    try:
        k = kde2d(np.column_stack([xs[ok], ys[ok]]), n=2 ** 7)
        ax.contourf(k.x_grid, k.y_grid, k.density, levels=12, cmap="Greys", alpha=0.75)
    except (KDEInputError, ValueError):
        pass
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
        if ok.sum() >= 5:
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


def _table(df: pd.DataFrame, float_fmt="{:.4g}", max_rows=None) -> str:
    if df is None or df.empty:
        return '<p class="note">none</p>'
    shown = df if max_rows is None else df.head(max_rows)
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in shown.columns)
    body = []
    for row in shown.itertuples(index=False):
        cells = []
        for v in row:
            if isinstance(v, (float, np.floating)):
                text = "" if not np.isfinite(v) else float_fmt.format(v)
            else:
                text = "" if v is None else str(v)
            cells.append(f"<td>{html.escape(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    more = ("" if max_rows is None or len(df) <= max_rows else
            f'<p class="note">{len(df) - max_rows} more rows in the CSV file.</p>')
    return f"<table><tr>{head}</tr>{''.join(body)}</table>{more}"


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
               picture_root: str = "..") -> tuple[str, dict[str, bytes]]:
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
    rep_kp, rep_fits = statistics.representative_keypoints, statistics.representative_fits
    pngs[f"{prefix}representative"] = plot_representatives(rep_fits)
    n_runs = "" if runs is None else (
        f"{len(runs)} runs ({int((runs['status'] != 'ok').sum())} failed), ")
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
             f"</title><style>{_CSS}</style></head><body>", nav,
             f"<h1>{html.escape(title)}</h1>",
             f"<p>{n_runs}{len(df)} detected cycles, <b>{len(valid)} valid curves</b>, "
             f"{len(df) - len(valid)} rejected.</p>"]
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
                  _table(rheology, max_rows=200)]
    rej = rejected_by_reason(df)
    parts += ["<h2>Rejected curves</h2>", _table(rej)]
    inv = df[~valid_mask(df)]
    if not inv.empty:
        items = []
        for row in inv.itertuples(index=False):
            link = f"{picture_root}/{row.night}/{row.run}/curves/{int(row.seq):04d}.png"
            items.append(f"<tr><td><a href='{html.escape(link)}'>{html.escape(row.curve_id)}"
                         f"</a></td><td>{html.escape(str(row.reject_reason))}</td></tr>")
        parts += ["<details><summary>list of the rejected curves</summary><table>"
                  "<tr><th>curve</th><th>reasons</th></tr>" + "".join(items)
                  + "</table></details>"]
    parts += ["</body></html>\n"]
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


def write_report(out_dir, result, progress=None) -> list[Path]:
    """Write ``OUT/report/index.html``, a page per night and the PNG plots.

    Parameters
    ----------
    out_dir : path-like
        The campaign output folder.
    result : trispec.pipeline.results.CampaignResult
        Reduced (``trispec.pipeline.campaign.reduce``): its ``classifier``,
        ``runs_table``, ``statistics``, ``night_statistics`` and ``rheology`` (if
        any) are shown; nothing is read back from OUT.
    progress : callable, optional
        Progress hook ``progress(stage, done, total)`` (pages).

    Returns
    -------
    list of pathlib.Path
        The HTML pages written (index first).
    """
    out_dir = Path(out_dir)
    rep = out_dir / "report"
    classifier, runs, rheology = result.classifier, result.runs_table, result.rheology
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
                            statistics=result.statistics)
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
        stats = result.night_statistics.get(night)
        if stats is None:  # a night whose runs all failed: no curves
            stats = _empty_statistics(sub)
        stem = _night_file(night)[:-5]
        page, pngs = build_page(sub, f"Night {night}", runs=nruns, rheology=nrheo, nav=nav,
                                prefix=f"{stem}_", statistics=stats)
        for name, png in sorted(pngs.items()):
            atomic_write_bytes(rep / "img" / f"{name}.png", png)
        atomic_write_text(rep / _night_file(night), page)
        written.append(rep / _night_file(night))
        hook("report", i, total)
    return written


def _empty_statistics(df):
    e = pd.DataFrame()
    return Statistics(class_table(df), cof_histogram(df), e, e, e)
