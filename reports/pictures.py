"""Curve pictures ``OUT/<night>/<run>/curves/<seq>.png`` (thesis 5.4.6.2, Fig. 5.21).

One picture per detected cycle: the traction half (slip > 0) and the braking half
(slip < 0) of the filtered, decimated samples, the Eq. 5.2 fit of the traction side,
the key points of Fig. 5.27 (maximum, 0.9 maximum, COF at 15 % slip, the tangent of
the initial slope, the classifier point at half the maximum slip) and the legend of
thesis 5.4.6.2: date and hour of the start, latitude and longitude at the start,
distance, train speed at the start, start/stop frames of the three cameras, COF at
half the maximum slip, duration, friction class, valid or the reject reason.

An inset (upper left, where the braking half never goes: its COF is negative) shows
the first :data:`INSET_SLIP_PCT` % of slip of the traction half, where the key
points, the initial-slope tangent and the fit sit within a few pixels of the main
axes.  The marker legend lists only what the picture draws (an invalid curve without
a fit gets no fit, tangent or key-point entries).  The text panel adds the normal
force, track and direction, the position source and, for a rejected curve, the
reasons in words (:data:`trispec.pipeline.reasons.REASONS`).

Speed: a :class:`CurvePainter` keeps one matplotlib figure (Agg canvas) whose
artists are updated in place for every curve; the rendered RGBA buffer is encoded
to PNG by OpenCV (no metadata, so the same inputs give byte-identical files).  On
one core this is about 10 ms per curve (``benchmarks/bench_reports.py``).
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import cv2
import numpy as np

from ..model.empirical import lognormal_traction
from ..atomic import atomic_write_bytes
from ..pipeline.reasons import REASONS
from ..pipeline.stats import is_true

#: Slip range [%] of the inset (the initial slope and the maximum live there).
INSET_SLIP_PCT = 3.0

__all__ = ["CurvePainter", "curve_legend_lines", "write_run_pictures"]

#: Marker colours per friction class (matplotlib colour names).
CLASS_RGB = {"low": (214, 39, 40), "medium": (230, 120, 0), "high": (44, 160, 44)}


def _num(v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def _fmt(v, nd=3, unit="") -> str:
    f = _num(v)
    if math.isnan(f):
        return "-"
    return f"{f:.{nd}f}{unit}"


def _frames(row, cam) -> str:
    a, b = row.get(f"frame{cam}_start"), row.get(f"frame{cam}_stop")
    if a is None or b is None or (isinstance(a, float) and math.isnan(a)):
        return "-"
    return f"{int(a)}-{int(b)}"


def _printable(text: str) -> str:
    """One legend line as text can be drawn: control characters (a CR in a run name)
    shown as ``?`` instead of breaking the text layout.
    """
    return "".join(c if c.isprintable() else "?" for c in str(text))


def _is_valid(row) -> bool:
    return is_true(row.get("valid"))


def _night_track(night) -> str:
    from ..pipeline.results import night_track

    t = night_track(str(night or ""))
    return f"{t} (night name)" if t else "-"


def curve_legend_lines(row: dict) -> list[str]:
    """Return the legend text of thesis 5.4.6.2 for a classifier row, one string a line."""
    start = str(row.get("start_utc", ""))
    date_hour = start.replace("T", " ").rstrip("Z")[:19] + " UTC" if start else "-"
    half = _num(row.get("slip_max_pct")) / 2
    lines = [
        f"{row.get('curve_id', '')}",
        f"start    {date_hour}",
        f"lat/lon  {_fmt(row.get('lat'), 6)} / {_fmt(row.get('lon'), 6)} deg",
        f"distance {_fmt(row.get('distance_m'), 1)} m",
        f"speed    {_fmt(row.get('train_speed_kmh'), 1)} km/h",
        f"frames   1: {_frames(row, 1)}",
        f"         2: {_frames(row, 2)}",
        f"         3: {_frames(row, 3)}",
        f"COF at {_fmt(half, 1)} % slip: {_fmt(row.get('cof_half_slip'), 3)}",
        f"duration {_fmt(row.get('duration_s'), 2)} s",
        f"class    {row.get('friction_class') or '-'}" if _is_valid(row) else
        f"class    - (its COF alone: {row.get('friction_class') or '-'})",
        f"normal force {_fmt(row.get('normal_force_n'), 0)} N",
        f"track    {row.get('track') or _night_track(row.get('night'))}",
    ]
    if row.get("direction"):
        lines += textwrap.wrap(f"         {row.get('direction')}", 44,
                               subsequent_indent=" " * 9)
    lines.append(f"position {row.get('position_source') or '-'}"
                 + {"odometer": " (bridged by the odometer)",
                    "extrapolated": " (beyond the last fix)"}.get(
                        row.get("position_source"), ""))
    if _is_valid(row):
        lines.append("valid")
    else:
        codes = [c for c in str(row.get("reject_reason") or "?").split(";") if c]
        lines.append(f"INVALID: {', '.join(codes)}")
        for c in codes:
            lines += textwrap.wrap(f"- {REASONS.get(c, 'unknown reason')}", 44,
                                   subsequent_indent="  ")
    if math.isfinite(_num(row.get("fit_a"))):
        lines.append(f"Eq. 5.2 a={_fmt(row.get('fit_a'), 3)} b={_fmt(row.get('fit_b'), 3)} "
                     f"c={_fmt(row.get('fit_c'), 3)}")
        lines.append(f"f_max {_fmt(row.get('cof_max'), 3)} at "
                     f"{_fmt(row.get('slip_at_cof_max'), 2)} %")
        lines.append(f"0.9 f_max at {_fmt(row.get('slip_at_cof_09max'), 2)} %")
        lines.append(f"f(15 %) {_fmt(row.get('cof_15'), 3)}, initial slope "
                     f"{_fmt(row.get('initial_slope'), 3)} 1/%")
    return lines


class CurvePainter:
    """Draws curve pictures on one reused figure.

    The static parts (axes, ticks, labels, the marker legend) are drawn once per
    axis-limit pair and kept as a background; each curve restores it, draws only its
    lines and markers (``draw_artist``) and writes the text legend with Pillow onto
    the buffer (matplotlib's text engine alone would cost about 40 ms per picture).
    The axes have fixed limits (``slip_lim_pct``, ``cof_lim``) so that pictures are
    comparable; a curve beyond them gets larger limits (a second background).

    Parameters
    ----------
    width_px, height_px : int
        Picture size [px].
    dpi : int
        Resolution used for fonts and line widths.
    slip_lim_pct, cof_lim : float
        Half-widths of the fixed axes [%], [-].
    png_compression : int
        zlib level 0-9 of the PNG encoder (lower: faster, larger files).
    """

    def __init__(self, width_px: int = 960, height_px: int = 560, dpi: int = 100,
                 slip_lim_pct: float = 20.0, cof_lim: float = 0.6, png_compression: int = 1):
        import os

        import matplotlib
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from PIL import ImageFont

        # no row filter and fast zlib: 2-3 times faster than the defaults, same size
        self.png_params = [cv2.IMWRITE_PNG_COMPRESSION, int(png_compression),
                           cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_NONE]
        self.size = (int(width_px), int(height_px))
        self.limits = (float(slip_lim_pct), float(cof_lim))
        fig = Figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(fig)
        self.fig = fig
        ax = fig.add_axes((0.075, 0.1, 0.55, 0.8))
        self.ax = ax
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.axvline(0.0, color="0.6", lw=0.6)
        ax.grid(True, color="0.9", lw=0.5)
        ax.set_xlabel("slip S [%]")
        ax.set_ylabel("coefficient of friction f [-]")
        ax.set_title("traction (S > 0) and braking (S < 0) halves of the cycle", fontsize=10)

        def line(*args, **kw):
            (art,) = ax.plot([], [], *args, animated=True, **kw)
            return art

        self.l_trac = line(".", ms=2.0, color="#1f77b4", label="traction (measured)")
        self.l_brake = line(".", ms=2.0, color="#9467bd", label="braking (measured)")
        self.l_fit = line("-", lw=1.8, color="k", label="Eq. 5.2 fit")
        self.l_tan = line("--", lw=0.9, color="0.35", label="initial slope")
        self.p_max = line("o", ms=7, mfc="none", mec="r", mew=1.5, label="f max")
        self.p_09 = line("s", ms=6, mfc="none", mec="m", mew=1.3, label="0.9 f max")
        self.p_15 = line("^", ms=6, mfc="none", mec="b", mew=1.3, label="f at 15 %")
        self.p_tan = line("D", ms=5, mfc="none", mec="0.3", mew=1.2, label="tangent point")
        self.p_half = line("*", ms=11, color="#ff7f0e", label="f at S_max / 2")
        self.dynamic = (self.l_trac, self.l_brake, self.l_fit, self.l_tan, self.p_max,
                        self.p_09, self.p_15, self.p_tan, self.p_half)
        # the inset: first INSET_SLIP_PCT % of the traction half
        pos = ax.get_position()
        axi = fig.add_axes((pos.x0 + 0.06 * pos.width, pos.y0 + 0.56 * pos.height,
                            0.36 * pos.width, 0.40 * pos.height))
        axi.set_xlim(0.0, INSET_SLIP_PCT)
        axi.tick_params(labelsize=6, pad=1)
        axi.grid(True, color="0.9", lw=0.4)
        axi.set_title(f"0-{INSET_SLIP_PCT:g} % slip", fontsize=7, pad=2)
        self.ax_in = axi

        def iline(*args, **kw):
            (art,) = axi.plot([], [], *args, animated=True, **kw)
            return art

        self.inset = (iline(".", ms=2.5, color="#1f77b4"), iline("-", lw=1.4, color="k"),
                      iline("--", lw=1.1, color="0.2"),
                      iline("o", ms=6, mfc="none", mec="r", mew=1.3),
                      iline("s", ms=5, mfc="none", mec="m", mew=1.2),
                      iline("D", ms=4, mfc="none", mec="0.3", mew=1.1))
        self._backgrounds = {}
        ttf = os.path.join(matplotlib.get_data_path(), "fonts", "ttf")
        self.font = ImageFont.truetype(os.path.join(ttf, "DejaVuSansMono.ttf"), 12)
        self.font_badge = ImageFont.truetype(os.path.join(ttf, "DejaVuSans-Bold.ttf"), 16)

    def _drawn(self) -> tuple:
        """Which of the dynamic artists have data (the legend lists only those)."""
        return tuple(len(a.get_xdata()) > 0 for a in self.dynamic)

    def _background(self, xlim: float, ylim: float):
        drawn = self._drawn()
        key = (xlim, ylim, drawn)
        bg = self._backgrounds.get(key)
        if bg is None:
            self.ax.set_xlim(-xlim, xlim)
            self.ax.set_ylim(-ylim, ylim)
            self.ax_in.set_ylim(0.0, ylim)
            old = self.ax.get_legend()
            if old is not None:
                old.remove()
            handles = [a for a, d in zip(self.dynamic, drawn, strict=True) if d]
            if handles:
                leg = self.ax.legend(handles=handles, loc="lower right", fontsize=7,
                                     framealpha=0.85)
                for h in leg.legend_handles:  # legend entries are static copies
                    h.set_animated(False)
            self.canvas.draw()
            bg = self.canvas.copy_from_bbox(self.fig.bbox)
            self._backgrounds[key] = bg
        elif (tuple(self.ax.get_xlim()), tuple(self.ax.get_ylim())) != ((-xlim, xlim),
                                                                         (-ylim, ylim)):
            self.ax.set_xlim(-xlim, xlim)
            self.ax.set_ylim(-ylim, ylim)
            self.ax_in.set_ylim(0.0, ylim)
        return bg

    def _update(self, row: dict, curve) -> tuple[float, float]:
        s = np.asarray(getattr(curve, "slip_pct", []), dtype=float)
        f = np.asarray(getattr(curve, "cof", []), dtype=float)
        nt = int(getattr(curve, "n_traction", 0) or 0)
        self.l_trac.set_data(s[:nt], f[:nt])
        self.l_brake.set_data(s[nt:], f[nt:])
        a, b, c = (_num(row.get(k)) for k in ("fit_a", "fit_b", "fit_c"))
        smax = _num(row.get("slip_max_pct"))
        xlim, ylim = self.limits
        fin = np.isfinite(s) & np.isfinite(f)
        if fin.any():
            while float(np.max(np.abs(s[fin]))) > xlim:
                xlim *= 2
            while float(np.max(np.abs(f[fin]))) > ylim:
                ylim *= 2
        if all(math.isfinite(x) for x in (a, b, c)) and c > 0:
            sg = np.linspace(1e-3, xlim, 300)
            self.l_fit.set_data(sg, lognormal_traction(sg, a, b, c))
            st = math.exp(b - c / 2)
            slope = _num(row.get("initial_slope"))
            if math.isfinite(slope) and math.isfinite(st):
                self.l_tan.set_data([0.0, 2 * st], [0.0, 2 * st * slope])
                self.p_tan.set_data([st], [float(lognormal_traction(st, a, b, c))])
            else:
                self.l_tan.set_data([], [])
                self.p_tan.set_data([], [])
        else:
            for art in (self.l_fit, self.l_tan, self.p_tan):
                art.set_data([], [])
        for art, xs, ys in ((self.p_max, "slip_at_cof_max", "cof_max"),
                            (self.p_09, "slip_at_cof_09max", "cof_09max")):
            x, y = _num(row.get(xs)), _num(row.get(ys))
            art.set_data(([x], [y]) if math.isfinite(x) and math.isfinite(y) else ([], []))
        y15 = _num(row.get("cof_15"))
        self.p_15.set_data(([15.0], [y15]) if math.isfinite(y15) else ([], []))
        yh = _num(row.get("cof_half_slip"))
        self.p_half.set_data(([smax / 2], [yh]) if math.isfinite(yh) and math.isfinite(smax)
                             else ([], []))
        # the inset repeats the traction half, fit, tangent and the near key points
        in_trac, in_fit, in_tan, in_max, in_09, in_tp = self.inset
        m = s[:nt] <= INSET_SLIP_PCT * 1.05
        in_trac.set_data(s[:nt][m], f[:nt][m])
        if len(self.l_fit.get_xdata()):
            sg = np.linspace(1e-3, INSET_SLIP_PCT, 200)
            in_fit.set_data(sg, lognormal_traction(sg, a, b, c))
        else:
            in_fit.set_data([], [])
        in_tan.set_data(*self.l_tan.get_data())
        for dst, src in ((in_max, self.p_max), (in_09, self.p_09), (in_tp, self.p_tan)):
            dst.set_data(*src.get_data())
        return xlim, ylim

    def render(self, row: dict, curve=None) -> np.ndarray:
        """Draw the plot of one curve; returns the canvas buffer as RGBA (h, w, 4).

        The text panel is not included (see :meth:`render_bgr`).  The array is a
        view of the canvas: copy it before the next call.

        Parameters
        ----------
        row : dict
            The classifier row of the cycle (contract B.1 columns).
        curve : trispec.pipeline.runner.CurveData, optional
            The filtered, decimated samples (traction half first).
        """
        xlim, ylim = self._update(row, curve)
        bg = self._background(xlim, ylim)
        self.canvas.restore_region(bg)
        for art in self.dynamic:
            self.ax.draw_artist(art)
        for art in self.inset:
            self.ax_in.draw_artist(art)
        return np.asarray(self.canvas.buffer_rgba())

    def _panel(self, row: dict) -> np.ndarray:
        """Draw the text panel right of the axes (RGB) with Pillow."""
        from PIL import Image, ImageDraw

        w, h = self.size
        x0 = int(0.645 * w)
        img = Image.new("RGB", (w - x0, h), (255, 255, 255))
        draw = ImageDraw.Draw(img)
        valid = _is_valid(row)
        cls = row.get("friction_class") or ""
        colour = CLASS_RGB.get(cls, (0, 0, 0)) if valid else (90, 90, 90)
        badge = f"{cls.upper() or '-'} friction" if valid else "INVALID"
        draw.text((8, 14), badge, font=self.font_badge, fill=colour)
        lines = [_printable(s) for s in curve_legend_lines(row)]
        draw.multiline_text((8, 48), "\n".join(lines), font=self.font,
                            fill=(0, 0, 0), spacing=5)
        return np.asarray(img)

    def render_bgr(self, row: dict, curve=None) -> np.ndarray:
        """Draw the whole picture (plot and text panel) as a BGR array (OpenCV order)."""
        out = cv2.cvtColor(self.render(row, curve), cv2.COLOR_RGBA2BGR)
        panel = self._panel(row)
        out[:, out.shape[1] - panel.shape[1]:] = panel[:, :, ::-1]
        return out

    def png_bytes(self, row: dict, curve=None) -> bytes:
        """Draw one curve and encode it as PNG (deterministic bytes)."""
        ok, enc = cv2.imencode(".png", self.render_bgr(row, curve), self.png_params)
        if not ok:
            raise RuntimeError("cv2.imencode could not encode the curve picture as PNG.")
        return enc.tobytes()


def write_run_pictures(out_dir, run_result, painter: CurvePainter | None = None) -> list[Path]:
    """Write ``<out_dir>/<night>/<run>/curves/<seq>.png`` for every cycle of a run.

    Parameters
    ----------
    out_dir : path-like
        The campaign output folder.
    run_result : trispec.pipeline.runner.RunResult
    painter : CurvePainter, optional
        Reused between runs when given.

    Returns
    -------
    list of pathlib.Path
        The pictures written, in cycle order.
    """
    painter = painter or CurvePainter()
    base = Path(out_dir) / run_result.night / run_result.run / "curves"
    paths = []
    for row in run_result.rows:
        seq = int(row["seq"])
        p = base / f"{seq:04d}.png"
        atomic_write_bytes(p, painter.png_bytes(row, run_result.curves.get(seq)))
        paths.append(p)
    return paths
