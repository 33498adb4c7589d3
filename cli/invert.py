"""``trispec-process invert CURVE.tsv``: the rheology of the layer behind one curve.

Registered lazily by :mod:`trispec.cli` (the rheology package loads scipy).  Prints
one JSON object: ``model`` and its parameters (for ``bl`` at least ``f_c`` and
``s_ep_pct``), their standard errors (``<name>_se``) and 95 % intervals, a ``status``
per parameter (fitted = identified by the data / fixed / at_bound / not_identified),
``rms``, ``bic``, ``aicc``, the ``criteria`` of every model tried, ``reason`` and the
inputs used with where each came from (``inputs.sources``).

Where the speed and the load come from
--------------------------------------
A curve inside an output tree (``OUT/<night>/<run>/curves/NNNN.tsv`` with
``OUT/classifier.csv``) is inverted at the train speed, the normal force and with
the class of its classifier row, with the measuring-wheel geometry and the
``min_slip_pct`` of that run (``OUT/provenance.json``), through the same batched
path as the rheology stage: the answer is the curve's row of ``OUT/rheology.csv``.
``--normal-load`` / ``--speed-kmh`` given there override the row, with a note on
stderr where they differ.  Elsewhere both should be given; a missing one falls back
to the nominal 1.2 kN / 80 km/h and stderr says so (one note, printed once the curve
has been read, so that it never precedes an unrelated error).

What is refused (exit 2, one line naming the option, the file and line)
-----------------------------------------------------------------------
The options are range-checked before anything is read: ``--speed-kmh`` in (0, 500]
km/h (no train runs faster), ``--normal-load`` in (0, 1e5] N (the measuring wheel is
loaded with about 1.2 kN; 100 kN is already a full-size wheel), ``--viscosity`` > 0
and finite, ``--temperature`` above absolute zero.  A classifier row whose speed or
load lies outside those ranges (inf, 1e308, <= 0) is refused naming
``OUT/classifier.csv``, its line and the curve (an empty cell is the documented
fallback to the nominal value).  A curve with a non-finite value or a COF with
``|f| > 5`` (no friction coefficient is that large; such a number is a damaged file)
is refused naming the TSV and its line.  Errors of the model (no convergence, an
input it refuses) are one line of at most 500 characters.  A damaged, truncated or
missing ``OUT/classifier.csv`` or ``OUT/provenance.json`` inside an output tree is a
warning naming the file; the curve is then inverted with the fallbacks above.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from types import SimpleNamespace

import click

from trispec.model.parameters import TRISPEC_WHEEL

from ..ingest.curves import CurveFileError, read_curve_tsv
from ..pipeline.rheology import (
    CHOICES,
    DEFAULT_INLET_TEMPERATURE,
    DEFAULT_VISCOSITY,
    MIN_SLIP_PCT,
    RheologyError,
    invert_many,
)

__all__ = ["curve_context", "invert", "read_curve_tsv"]

NOMINAL_SPEED_KMH = 80.0
"""Speed [km/h] assumed for a curve outside an output tree without ``--speed-kmh``."""

#: Range of --speed-kmh and of the classifier row's train_speed_kmh [km/h].
SPEED_RANGE_KMH = (0.0, 500.0)

#: Range of --normal-load and of the classifier row's normal_force_n [N]: the
#: measuring wheel runs at about 1.2 kN; 100 kN is already a full-size railway wheel.
LOAD_RANGE_N = (0.0, 1e5)

#: Largest |COF| accepted in a curve TSV [-]: no friction coefficient is that large.
MAX_ABS_COF = 5.0

#: Longest error message printed [characters].
MAX_MESSAGE = 500


class InvertError(click.ClickException):
    """A refused input of ``invert``: one line, exit 2 (``invert`` has no runs to fail)."""

    exit_code = 2

    def __init__(self, message):
        super().__init__(_bound(message))


def _bound(message) -> str:
    text = " ".join(str(message).split())
    if len(text) > MAX_MESSAGE:
        text = text[:MAX_MESSAGE] + f"... ({len(text) - MAX_MESSAGE} more characters)"
    return text


def _warn(msg):
    click.echo(f"invert: warning: {_bound(msg)}", err=True)


_GEOMETRY = (
    "wheel_diameter_m",
    "wheel_profile_radius_m",
    "rail_profile_radius_m",
    "youngs_modulus_pa",
    "poisson_ratio",
)


def curve_context(curve: Path) -> dict | None:
    """The classifier row, geometry and settings of a curve inside an output tree.

    Parameters
    ----------
    curve : Path
        ``OUT/<night>/<run>/curves/NNNN.tsv``.

    Returns
    -------
    dict or None
        ``{"out", "curve_id", "speed_kmh", "normal_load_n", "friction_class", "valid",
        "calibration" (an object with the measuring-wheel geometry, or None),
        "min_slip_pct" (or None), "table" (OUT/classifier.csv), "line" (its 1-based
        line of the row)}``; ``None`` when the file is not in such a tree or
        ``OUT/classifier.csv`` has no usable row for it.

    Notes
    -----
    Inside an output tree (the path has the shape ``.../curves/NNNN.tsv``) a missing,
    unreadable or damaged ``OUT/classifier.csv``, a missing row and a damaged
    ``OUT/provenance.json`` are warnings on stderr naming the file (and line), and the
    documented fallbacks apply: the user can still invert the curve with options.
    """
    p = Path(curve).resolve()
    if p.parent.name != "curves" or len(p.parents) < 4:
        return None
    try:
        seq = int(p.stem)
    except ValueError:
        return None
    out = p.parents[3]
    table = out / "classifier.csv"
    night, run = p.parents[2].name, p.parents[1].name
    cid = f"{night}/{run}/{seq:04d}"
    if not table.is_file():
        _warn(f"{table} not found: {cid} is inverted without its classifier row.")
        return None
    import pandas as pd

    try:
        df = pd.read_csv(table, dtype={"curve_id": str, "night": str, "run": str})
    except (OSError, ValueError) as exc:  # pandas' ParserError and EmptyDataError too
        m = re.search(r"line (\d+)", str(exc))
        where = f"{table}, line {m.group(1)}" if m else str(table)
        _warn(f"{where}: cannot be read ({exc}); {cid} is inverted without its classifier row.")
        return None
    try:
        raw = table.read_bytes()
    except OSError:
        raw = b""
    if raw and not raw.endswith(b"\n") and len(df):
        # the last line was cut (a killed writer, a full disk): "60" may read as "6"
        last = raw.count(b"\n") + 1
        _warn(f"{table}, line {last}: incomplete (the file is truncated); that row is not used.")
        df = df.iloc[:-1]
    if "curve_id" not in df:
        _warn(f"{table}: no curve_id column; {cid} is inverted without its classifier row.")
        return None
    parts = df["curve_id"].astype(str).str.split("/", expand=True)
    if parts.shape[1] < 3:
        _warn(
            f"{table} has no row for {cid} (a truncated file?); it is inverted without "
            "its classifier row."
        )
        return None
    seqs = pd.to_numeric(parts[2], errors="coerce")
    hit = df[(parts[0] == night) & (parts[1] == run) & (seqs == seq)]
    if hit.empty:
        _warn(
            f"{table} has no row for {cid} (a truncated file?); it is inverted without "
            "its classifier row."
        )
        return None
    row = hit.iloc[0]
    line = int(df.index.get_loc(hit.index[0])) + 2  # the header is line 1

    def num(col):
        if col not in row:
            return float("nan")
        return float(pd.to_numeric(row.get(col), errors="coerce"))

    ctx = {
        "out": out,
        "curve_id": cid,
        "table": table,
        "line": line,
        "speed_kmh": num("train_speed_kmh"),
        "normal_load_n": num("normal_force_n"),
        "friction_class": str(row.get("friction_class", "")),
        "valid": str(row.get("valid", "")).lower() in ("true", "1"),
        "calibration": None,
        "min_slip_pct": None,
    }
    prov = out / "provenance.json"
    d = {}
    if prov.is_file():
        try:
            d = json.loads(prov.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:  # UnicodeDecodeError is a ValueError
            ln = getattr(exc, "lineno", None)
            where = f"{prov}, line {ln}" if ln else str(prov)
            _warn(
                f"{where}: cannot be read ({exc}); the thesis wheel and the default "
                "min_slip_pct are used."
            )
            d = {}
        if not isinstance(d, dict):
            _warn(
                f"{prov}: not a JSON object; the thesis wheel and the default "
                "min_slip_pct are used."
            )
            d = {}
    runs = d.get("runs")
    for r in runs if isinstance(runs, list) else []:
        cal = r.get("calibration") if isinstance(r, dict) else None
        if r.get("run_id") == f"{night}/{run}" and isinstance(cal, dict):
            if all(
                isinstance(cal.get(k), (int, float)) and math.isfinite(cal[k]) for k in _GEOMETRY
            ):
                ctx["calibration"] = SimpleNamespace(**{k: float(cal[k]) for k in _GEOMETRY})
    cfg = d.get("config")
    rh = cfg.get("rheology") if isinstance(cfg, dict) else None
    if isinstance(rh, dict) and isinstance(rh.get("min_slip_pct"), (int, float)):
        if 0 <= rh["min_slip_pct"] <= 10:
            ctx["min_slip_pct"] = float(rh["min_slip_pct"])
    return ctx


def _note(msg):
    click.echo(f"invert: {msg}", err=True)


def _check_options(normal_load, speed_kmh, viscosity, temperature, min_slip_pct):
    """Range checks of the numeric options, before anything is read (usage error)."""
    lo, hi = SPEED_RANGE_KMH
    if speed_kmh is not None and not (lo < speed_kmh <= hi):
        raise click.BadParameter(
            f"must be a train speed in ({lo:g}, {hi:g}] km/h, got {speed_kmh!r}.",
            param_hint="--speed-kmh",
        )
    lo, hi = LOAD_RANGE_N
    if normal_load is not None and not (lo < normal_load <= hi):
        raise click.BadParameter(
            f"must be in ({lo:g}, {hi:g}] N (the measuring wheel runs at about "
            f"{TRISPEC_WHEEL.normal_load:g} N), got {normal_load!r}.",
            param_hint="--normal-load",
        )
    if not (math.isfinite(viscosity) and viscosity > 0):
        raise click.BadParameter(
            f"must be a positive finite viscosity [Pa s], got {viscosity!r}.",
            param_hint="--viscosity",
        )
    if not (math.isfinite(temperature) and temperature > -273.15):
        raise click.BadParameter(
            f"must be a finite temperature above absolute zero (-273.15 degC), got "
            f"{temperature!r}.",
            param_hint="--temperature",
        )
    if min_slip_pct is not None and not math.isfinite(min_slip_pct):
        raise click.BadParameter(
            f"must be finite, got {min_slip_pct!r}.", param_hint="--min-slip-pct"
        )


def _data_lines(curve: Path) -> list[int]:
    """1-based file lines of the data rows (what numpy.loadtxt reads: no blank, no '#')."""
    with open(curve, encoding="utf-8", errors="replace") as fh:
        return [i for i, text in enumerate(fh, start=1) if i > 1 and text.split("#", 1)[0].strip()]


def _read_curve(curve: Path):
    """The curve's arrays, or an InvertError naming the TSV and its 1-based line.

    numpy says "row 0, column 2" (0-based data rows); the user needs the file line.
    Non-finite values and a COF with ``|f| > MAX_ABS_COF`` are refused here: no
    friction coefficient is that large, such a number is a damaged file.
    """
    import numpy as np

    try:
        sp, f = read_curve_tsv(curve)
    except CurveFileError as exc:
        msg = exc.message
        m = re.search(r"\brow (\d+)(?:, column (\d+))?", msg)
        line = exc.line
        if m:
            lines = _data_lines(curve)
            k = int(m.group(1))
            line = lines[k] if k < len(lines) else k + 2
            col = f", column {m.group(2)}" if m.group(2) else ""
            msg = msg[: m.start()] + f"line {line}{col}" + msg[m.end() :]
            line = None  # already in the message
        where = f"{curve}" + (f", line {line}" if line else "")
        raise InvertError(f"{where}: {msg}") from None
    if sp.size == 0:
        raise InvertError(f"{curve}: no data lines after the header.")
    bad = ~(np.isfinite(sp) & np.isfinite(f)) | (np.abs(f) > MAX_ABS_COF)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        lines = _data_lines(curve)
        line = lines[k] if k < len(lines) else k + 2
        if not (np.isfinite(sp[k]) and np.isfinite(f[k])):
            what = f"slip_pct {sp[k]!r}, cof {f[k]!r}: values must be finite"
        else:
            what = (
                f"cof {f[k]:g} is not a friction coefficient (|cof| > {MAX_ABS_COF:g}); "
                "the file is damaged"
            )
        raise InvertError(f"{curve}, line {line}: {what} ({int(bad.sum())} such line(s)).")
    return sp, f


def _side_hint(sp, side, min_slip_pct):
    """A hint to the side that has the points, where the chosen one has too few."""
    import numpy as np

    n_trac = int(np.sum(sp >= min_slip_pct))
    n_brake = int(np.sum(sp <= -min_slip_pct))
    if side == "traction" and n_brake >= 8 and n_trac < 8:
        return f"; the braking side has {n_brake} points: try --side braking"
    if side == "braking" and n_trac >= 8 and n_brake < 8:
        return f"; the traction side has {n_trac} points: try --side traction"
    return ""


@click.command()
@click.argument("curve", type=click.Path(dir_okay=False, exists=True, path_type=Path))
@click.option(
    "--model",
    type=click.Choice(CHOICES),
    default="auto",
    show_default=True,
    help="Rheological model; auto chooses (BIC, bounds, identifiability) and says why.",
)
@click.option(
    "--calibration",
    "calibration_file",
    type=click.Path(dir_okay=False, exists=True, path_type=Path),
    help="calibration.toml (wheel and rail geometry, steel); default: the run's "
    "geometry in an output tree, else the thesis wheel.",
)
@click.option(
    "--normal-load",
    type=float,
    default=None,
    help="Measured normal load Fz [N], in (0, 1e5]; default: the curve's classifier row "
    "in an output tree, else the nominal 1200 N (with a note).",
)
@click.option(
    "--speed-kmh",
    type=float,
    default=None,
    help="Train speed [km/h], in (0, 500]; default: the curve's classifier row in an "
    "output tree, else the nominal 80 km/h (with a note).",
)
@click.option(
    "--viscosity",
    type=float,
    default=DEFAULT_VISCOSITY,
    show_default=True,
    help="Inlet viscosity eta_0 [Pa s] (> 0), fixed in EHL fits.",
)
@click.option(
    "--temperature",
    type=float,
    default=DEFAULT_INLET_TEMPERATURE,
    show_default=True,
    help="Ambient/inlet temperature [degC] (above -273.15).",
)
@click.option(
    "--side",
    type=click.Choice(["traction", "braking", "both"]),
    default="traction",
    show_default=True,
    help="Which half of the curve to fit.",
)
@click.option(
    "--min-slip-pct",
    type=click.FloatRange(0.0, 10.0),
    default=None,
    help=f"Leave out slips below this [%] (the force filter shapes the start); default "
    f"the run's setting in an output tree, else {MIN_SLIP_PCT}.",
)
def invert(
    curve,
    model,
    calibration_file,
    normal_load,
    speed_kmh,
    viscosity,
    temperature,
    side,
    min_slip_pct,
):
    """Invert the friction model for the layer behind the traction curve CURVE.tsv."""
    import numpy as np

    from ..model.errors import ConvergenceError, ModelInputError

    _check_options(normal_load, speed_kmh, viscosity, temperature, min_slip_pct)
    cal = None
    sources = {}
    if calibration_file is not None:
        from ..ingest.calibration import CalibrationError, load_calibration

        try:
            cal = load_calibration(calibration_file)
        except (CalibrationError, ValueError) as exc:
            raise InvertError(str(exc)) from None
        sources["calibration"] = str(calibration_file)
    ctx = curve_context(curve)
    if calibration_file is None:
        if ctx is not None and ctx["calibration"] is not None:
            cal = ctx["calibration"]
            sources["calibration"] = "provenance.json (the run's geometry)"
        else:
            sources["calibration"] = "thesis wheel (TRISPEC_WHEEL)"
    notes, assumed = [], []
    for name, given, key, col, nominal, unit, opt, (lo, hi) in (
        (
            "normal load",
            normal_load,
            "normal_load_n",
            "normal_force_n",
            TRISPEC_WHEEL.normal_load,
            "N",
            "--normal-load",
            LOAD_RANGE_N,
        ),
        (
            "speed",
            speed_kmh,
            "speed_kmh",
            "train_speed_kmh",
            NOMINAL_SPEED_KMH,
            "km/h",
            "--speed-kmh",
            SPEED_RANGE_KMH,
        ),
    ):
        row = ctx[key] if ctx is not None else float("nan")
        if given is not None:
            sources[key] = "option"
            if ctx is not None and row == row and abs(given - row) > 1e-6 * max(abs(row), 1):
                notes.append(
                    f"{opt} {given:g} {unit} overrides the classifier row of "
                    f"{ctx['curve_id']} ({row:g} {unit}); the answer differs from rheology.csv."
                )
            value = given
        elif ctx is not None and row == row:
            if not (lo < row <= hi):
                raise InvertError(
                    f"{ctx['table']}, line {ctx['line']}: {col} {row!r} of {ctx['curve_id']} "
                    f"({curve}) is not a {name} in ({lo:g}, {hi:g}] {unit}; give {opt}."
                )
            sources[key] = f"classifier.csv row {ctx['curve_id']}"
            value = row
        else:
            assumed.append((name, nominal, unit, opt))
            sources[key] = "nominal default"
            value = nominal
        if key == "normal_load_n":
            normal_load = value
        else:
            speed_kmh = value
    if assumed:
        where = (
            f"the classifier row of {ctx['curve_id']} ({ctx['table']}, line {ctx['line']}) "
            "has no " + " and no ".join(a[0] for a in assumed)
            if ctx is not None
            else f"{curve} is not inside an output tree with a classifier row for it"
        )
        notes.append(
            f"{where}; assumed the "
            + " and the ".join(f"nominal {n} {v:g} {u}" for n, v, u, _ in assumed)
            + ". Pass "
            + " / ".join(o for *_, o in assumed)
            + " to set it."
        )
    if min_slip_pct is None:
        if ctx is not None and ctx["min_slip_pct"] is not None:
            min_slip_pct = ctx["min_slip_pct"]
            sources["min_slip_pct"] = "provenance.json (the run's setting)"
        else:
            min_slip_pct = MIN_SLIP_PCT
            sources["min_slip_pct"] = "default"
    else:
        sources["min_slip_pct"] = "option"
    sp, f = _read_curve(curve)
    for msg in notes:  # after the curve is read: never before an unrelated error
        _note(msg)
    try:
        # the stage's path (batched fits, one problem): the row of rheology.csv;
        # NaN/inf of the trial fits are handled inside, their warnings are noise here
        with np.errstate(all="ignore"):
            res = invert_many(
                [(sp, f)],
                speed_kmh=speed_kmh,
                normal_load=normal_load,
                model=model,
                calibration=cal,
                viscosity=viscosity,
                inlet_temperature=temperature,
                side=side,
                min_slip_pct=min_slip_pct,
            )[0]
        if res.model == "none":
            raise RheologyError(res.message)
    except (RheologyError, ModelInputError, ConvergenceError) as exc:
        raise InvertError(f"{curve}: {exc}{_side_hint(sp, side, min_slip_pct)}") from None
    out = res.to_dict()
    out["inputs"] = {
        "curve": str(curve),
        "curve_id": None if ctx is None else ctx["curve_id"],
        "friction_class": None if ctx is None else ctx["friction_class"],
        "normal_load_n": normal_load,
        "speed_kmh": speed_kmh,
        "side": side,
        "min_slip_pct": min_slip_pct,
        "calibration": None if calibration_file is None else str(calibration_file),
        "sources": sources,
    }
    click.echo(json.dumps(out, indent=2, allow_nan=False))
