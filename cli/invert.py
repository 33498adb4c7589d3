"""``trispec-process invert CURVE.tsv``: the rheology of the layer behind one curve.

Registered lazily by :mod:`trispec.cli` (the rheology package loads scipy).  Prints
one JSON object: ``model`` and its
parameters (for ``bl`` at least ``f_c`` and ``s_ep_pct``), their standard errors
(``<name>_se``), a ``status`` per parameter (fitted / fixed / at_bound /
not_identified), ``rms``, ``bic``, ``reason`` and the inputs used.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from trispec.model.parameters import TRISPEC_WHEEL

from ..pipeline.rheology import (
    CHOICES,
    DEFAULT_INLET_TEMPERATURE,
    DEFAULT_VISCOSITY,
    MIN_SLIP_PCT,
    RheologyError,
    invert_curve,
)
from ..ingest.curves import CurveFileError, read_curve_tsv

__all__ = ["invert", "read_curve_tsv"]


@click.command()
@click.argument("curve", type=click.Path(dir_okay=False, exists=True, path_type=Path))
@click.option(
    "--model",
    type=click.Choice(CHOICES),
    default="auto",
    show_default=True,
    help="Rheological model; auto chooses by BIC and says why.",
)
@click.option(
    "--calibration",
    "calibration_file",
    type=click.Path(dir_okay=False, exists=True, path_type=Path),
    help="calibration.toml (wheel and rail geometry, steel); default: thesis wheel.",
)
@click.option(
    "--normal-load",
    type=float,
    default=TRISPEC_WHEEL.normal_load,
    show_default=True,
    help="Measured normal load Fz [N].",
)
@click.option(
    "--speed-kmh", type=float, default=80.0, show_default=True, help="Train speed [km/h]."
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
    default=MIN_SLIP_PCT,
    show_default=True,
    help="Leave out slips below this [%] (the force filter shapes the start).",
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
    cal = None
    if calibration_file is not None:
        from ..ingest.calibration import CalibrationError, load_calibration

        try:
            cal = load_calibration(calibration_file)
        except CalibrationError as exc:
            raise click.UsageError(str(exc)) from None
    try:
        sp, f = read_curve_tsv(curve)
        res = invert_curve(
            sp,
            f,
            model=model,
            speed_kmh=speed_kmh,
            normal_load=normal_load,
            calibration=cal,
            viscosity=viscosity,
            inlet_temperature=temperature,
            side=side,
            min_slip_pct=min_slip_pct,
        )
    except (RheologyError, CurveFileError) as exc:
        raise click.ClickException(str(exc)) from None
    out = res.to_dict()
    out["inputs"] = {
        "curve": str(curve),
        "normal_load_n": normal_load,
        "speed_kmh": speed_kmh,
        "side": side,
        "min_slip_pct": min_slip_pct,
        "calibration": None if calibration_file is None else str(calibration_file),
    }
    click.echo(json.dumps(out, indent=2, allow_nan=False))
