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
to the nominal 1.2 kN / 80 km/h and stderr says so.
"""

from __future__ import annotations

import json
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
        "min_slip_pct" (or None)}``; ``None`` when the file is not in such a tree or
        ``OUT/classifier.csv`` has no row for it.

    Raises
    ------
    click.ClickException
        When ``OUT/classifier.csv`` exists but cannot be read.
    """
    p = Path(curve).resolve()
    if p.parent.name != "curves" or len(p.parents) < 4:
        return None
    out = p.parents[3]
    table = out / "classifier.csv"
    if not table.is_file():
        return None
    try:
        seq = int(p.stem)
    except ValueError:
        return None
    night, run = p.parents[2].name, p.parents[1].name
    import pandas as pd

    try:
        df = pd.read_csv(table, dtype={"curve_id": str, "night": str, "run": str})
    except (OSError, ValueError) as exc:
        raise click.ClickException(f"{table}: cannot be read ({exc}).") from None
    cid = f"{night}/{run}/{seq:04d}"
    if "curve_id" not in df:
        raise click.ClickException(f"{table}: no curve_id column.")
    parts = df["curve_id"].astype(str).str.split("/", expand=True)
    if parts.shape[1] < 3:
        return None
    seqs = pd.to_numeric(parts[2], errors="coerce")
    hit = df[(parts[0] == night) & (parts[1] == run) & (seqs == seq)]
    if hit.empty:
        return None
    row = hit.iloc[0]
    ctx = {
        "out": out,
        "curve_id": cid,
        "speed_kmh": float(pd.to_numeric(row.get("train_speed_kmh"), errors="coerce")),
        "normal_load_n": (
            float(pd.to_numeric(row.get("normal_force_n"), errors="coerce"))
            if "normal_force_n" in row
            else float("nan")
        ),
        "friction_class": str(row.get("friction_class", "")),
        "valid": str(row.get("valid", "")).lower() in ("true", "1"),
        "calibration": None,
        "min_slip_pct": None,
    }
    prov = out / "provenance.json"
    if prov.is_file():
        try:
            d = json.loads(prov.read_text())
        except (OSError, ValueError):
            d = {}
        runs = d.get("runs") if isinstance(d, dict) else None
        for r in runs if isinstance(runs, list) else []:
            cal = r.get("calibration") if isinstance(r, dict) else None
            if r.get("run_id") == f"{night}/{run}" and isinstance(cal, dict):
                if all(isinstance(cal.get(k), (int, float)) for k in _GEOMETRY):
                    ctx["calibration"] = SimpleNamespace(**{k: float(cal[k]) for k in _GEOMETRY})
        rh = (d.get("config") or {}).get("rheology") if isinstance(d, dict) else None
        if isinstance(rh, dict) and isinstance(rh.get("min_slip_pct"), (int, float)):
            ctx["min_slip_pct"] = float(rh["min_slip_pct"])
    return ctx


def _note(msg):
    click.echo(f"invert: {msg}", err=True)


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
    help="Measured normal load Fz [N]; default: the curve's classifier row in an "
    "output tree, else the nominal 1200 N (with a note).",
)
@click.option(
    "--speed-kmh",
    type=float,
    default=None,
    help="Train speed [km/h]; default: the curve's classifier row in an output tree, "
    "else the nominal 80 km/h (with a note).",
)
@click.option(
    "--viscosity",
    type=float,
    default=DEFAULT_VISCOSITY,
    show_default=True,
    help="Inlet viscosity eta_0 [Pa s], fixed in EHL fits.",
)
@click.option(
    "--temperature",
    type=float,
    default=DEFAULT_INLET_TEMPERATURE,
    show_default=True,
    help="Ambient/inlet temperature [degC].",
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
    ctx = curve_context(curve)
    sources = {}
    cal = None
    if calibration_file is not None:
        from ..ingest.calibration import CalibrationError, load_calibration

        try:
            cal = load_calibration(calibration_file)
        except CalibrationError as exc:
            raise click.UsageError(str(exc)) from None
        sources["calibration"] = str(calibration_file)
    elif ctx is not None and ctx["calibration"] is not None:
        cal = ctx["calibration"]
        sources["calibration"] = "provenance.json (the run's geometry)"
    else:
        sources["calibration"] = "thesis wheel (TRISPEC_WHEEL)"
    for name, given, key, nominal, unit in (
        ("normal load", normal_load, "normal_load_n", TRISPEC_WHEEL.normal_load, "N"),
        ("speed", speed_kmh, "speed_kmh", NOMINAL_SPEED_KMH, "km/h"),
    ):
        row = ctx[key] if ctx is not None else float("nan")
        if given is not None:
            sources[key] = "option"
            if ctx is not None and row == row and abs(given - row) > 1e-6 * max(abs(row), 1):
                _note(
                    f"--{'normal-load' if key == 'normal_load_n' else 'speed-kmh'} {given:g} "
                    f"{unit} overrides the classifier row of {ctx['curve_id']} ({row:g} {unit}); "
                    "the answer differs from rheology.csv."
                )
            value = given
        elif ctx is not None and row == row and row > 0:
            sources[key] = f"classifier.csv row {ctx['curve_id']}"
            value = row
        else:
            where = (
                f"the classifier row of {ctx['curve_id']} has no positive {name}"
                if ctx is not None
                else f"{curve} is not inside an output tree with a classifier row for it"
            )
            _note(
                f"{where}; assumed the nominal {name} {nominal:g} {unit}. "
                f"Pass --{'normal-load' if key == 'normal_load_n' else 'speed-kmh'} to set it."
            )
            sources[key] = "nominal default"
            value = nominal
        if key == "normal_load_n":
            normal_load = value
        else:
            speed_kmh = value
    if min_slip_pct is None:
        if ctx is not None and ctx["min_slip_pct"] is not None:
            min_slip_pct = ctx["min_slip_pct"]
            sources["min_slip_pct"] = "provenance.json (the run's setting)"
        else:
            min_slip_pct = MIN_SLIP_PCT
            sources["min_slip_pct"] = "default"
    else:
        sources["min_slip_pct"] = "option"
    try:
        sp, f = read_curve_tsv(curve)
        # the stage's path (batched fits, one problem): the row of rheology.csv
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
    except (RheologyError, CurveFileError) as exc:
        raise click.ClickException(str(exc)) from None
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
