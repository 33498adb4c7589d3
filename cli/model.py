"""``trispec-process model ...``: the friction model of the thesis for engineers.

Thin commands over :mod:`trispec.model`: they parse options, call one model function
and write its result (JSON to stdout, or CSV + PNG written atomically).
"""

from __future__ import annotations

import json
import math

import click

CONTACT_KEYS = {
    "semi_axis_x_m": "semi-axis of the contact ellipse along x, the rolling direction of body 1 "
    "(thesis a) [m]",
    "semi_axis_y_m": "semi-axis of the contact ellipse along y, lateral (thesis b) [m]",
    "mean_pressure_pa": "mean Hertz pressure p_m = F_N / (pi a b) [Pa] (Eq. E.4)",
    "max_pressure_pa": "maximum Hertz pressure p_0 = 1.5 p_m [Pa] (Eq. E.5)",
    "approach_m": "normal approach (mutual indentation) of the two bodies delta [m] (Eq. E.3)",
    "area_m2": "nominal contact area pi a b [m^2]",
    "ellipticity_ratio": "kappa = a / b [-]",
    "radius_x_m": "combined principal radius R_x along the ellipse's x axis [m] (Eq. E.15/E.16)",
    "radius_y_m": "combined principal radius R_y along the ellipse's y axis [m]",
    "ellipse_angle_deg": "angle from body 1's x axis to the ellipse's x axis [deg] "
    "(0 without attack angle)",
    "normal_load_n": "the normal load used [N]",
    "reduced_modulus_pa": "the reduced modulus E' used [Pa]",
    "attack_angle_deg": "the attack angle used [deg]",
    "approximation": "'exact' (elliptic integrals solved exactly) or 'reussner' (Eq. E.10-E.12)",
}


def _keys_help(keys: dict[str, str]) -> str:
    return "\n\n".join(f"  {k}: {v}" for k, v in keys.items())


def _check_stem(ctx, param, value):
    """``--stem``: a plain file name (no folder, not hidden, not empty)."""
    v = str(value)
    if not v.strip() or "/" in v or "\\" in v or v.startswith(".") or "\0" in v:
        raise click.BadParameter(
            f"must be a plain file name (no '/' or '\\', not empty, not starting with '.'), "
            f"got {value!r}; the folder is --out-dir."
        )
    return v


#: Strings --set-param heating=... accepts (case-insensitive).
_BOOLEANS = {"true": True, "1": True, "yes": True, "false": False, "0": False, "no": False}

#: String-valued parameters and their allowed values.
_STRING_KEYS = {"approximation": ("exact", "reussner"), "model": ("bl", "eyring", "maxwell")}

#: Parameters that must be > 0 where given (SI units; inf allowed only where listed).
_POSITIVE = {
    "radius_x",
    "radius_y",
    "normal_load",
    "reduced_modulus",
    "viscosity",
    "eyring_stress",
    "summit_density",
    "summit_radius",
    "summit_std",
    "surface_std",
    "elastic_plastic_slip",
    "viscosity_infinity",
    "roelands_reference_pressure",
    "pressure_viscosity",
    "eyring_reference_pressure",
    "eyring_reference_velocity",
    "boundary_friction",
    "shear_modulus",
    "oil_inlet_thickness",
    "pressure_viscosity_index",
    "temperature_viscosity_index",
}

#: Parameters where inf has a meaning (a flat direction, Eyring without elasticity,
#: a fully flooded inlet).
_INF_OK = {"radius_x", "radius_y", "shear_modulus", "oil_inlet_thickness"}

#: Keys of a parameter file that document, not parametrise.
_DOC_KEYS = {"name", "source", "units", "description"}


def _check_value(key, value, where="--set-param"):
    """Refuse a parameter value that makes no physical sense, naming the key."""
    if value is None or isinstance(value, str) or isinstance(value, bool):
        return
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and key not in _INF_OK):
        raise click.BadParameter(f"{key} must be finite, got {value!r}.", param_hint=where)
    if key in _POSITIVE and not v > 0:
        raise click.BadParameter(f"{key} must be > 0, got {value!r}.", param_hint=where)
    if key == "inlet_temperature" and not v > -273.15:
        raise click.BadParameter(
            f"{key} [degC] must be above absolute zero (-273.15), got {value!r}.",
            param_hint=where,
        )


def _parse_override(item):
    """One ``--set-param KEY=VALUE``: (key, value) with the value typed by its key."""
    if "=" not in item:
        raise click.BadParameter(f"expects KEY=VALUE, got {item!r}.", param_hint="--set-param")
    key, value = (t.strip() for t in item.split("=", 1))
    if not key:
        raise click.BadParameter(f"no key in {item!r}.", param_hint="--set-param")
    if not value:
        raise click.BadParameter(f"{key}: no value (KEY=VALUE).", param_hint="--set-param")
    if key == "heating":
        if value.lower() not in _BOOLEANS:
            raise click.BadParameter(
                f"heating must be true/false/1/0/yes/no, got {value!r}.", param_hint="--set-param"
            )
        return key, _BOOLEANS[value.lower()]
    if key in _STRING_KEYS:
        if value.lower() not in _STRING_KEYS[key]:
            raise click.BadParameter(
                f"{key} must be one of {', '.join(_STRING_KEYS[key])}, got {value!r}.",
                param_hint="--set-param",
            )
        return key, value.lower()
    if value.lower() == "none":
        return key, None
    try:
        v = float(value)
    except ValueError:
        raise click.BadParameter(
            f"{key} must be a number (SI units), got {value!r}.", param_hint="--set-param"
        ) from None
    _check_value(key, v)
    return key, v


def _read_params_file(path) -> dict:
    """A ``--params`` TOML file, checked for shape; errors name the file (and line or key).

    ``sets`` may be a list of set names or one name as a string.  Every other top-level
    value must be a number, a boolean ``heating``, one of the string parameters, a
    documentation string (name, source, units, description) or the ``roughness`` table.
    """
    import tomllib

    try:
        with open(path, "rb") as fh:
            data = tomllib.loads(fh.read().decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise click.BadParameter(
            f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start}).", param_hint="--params"
        ) from None
    except tomllib.TOMLDecodeError as exc:
        import re

        msg = str(exc)
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        if m:
            msg = f"line {m.group(1)}: {msg[: m.start()].strip()} (column {m.group(2)})"
        raise click.BadParameter(
            f"{path}, {msg}" if m else f"{path}: {msg}", param_hint="--params"
        ) from None
    sets = data.get("sets", [])
    if isinstance(sets, str):
        sets = [sets]
    if not (isinstance(sets, list) and all(isinstance(s, str) for s in sets)):
        raise click.BadParameter(
            f"{path}: sets: must be a list of set names (or one name), got {sets!r}.",
            param_hint="--params",
        )
    data["sets"] = sets
    for key, v in data.items():
        if key in ("sets", "roughness") or key in _DOC_KEYS:
            if key == "roughness" and not isinstance(v, dict):
                raise click.BadParameter(
                    f"{path}: roughness: must be a table.", param_hint="--params"
                )
            continue
        if key == "heating":
            ok = isinstance(v, bool)
        elif key in _STRING_KEYS:
            ok = isinstance(v, str) and v in _STRING_KEYS[key]
        else:
            ok = isinstance(v, (int, float)) and not isinstance(v, bool)
        if not ok:
            kind = type(v).__name__.replace("dict", "table").replace("list", "array")
            want = (
                "true or false"
                if key == "heating"
                else " or ".join(_STRING_KEYS[key])
                if key in _STRING_KEYS
                else "a number (SI units)"
            )
            raise click.BadParameter(
                f"{path}: {key}: must be {want}, got a {kind} {v!r}.", param_hint="--params"
            )
        try:
            _check_value(key, v, where="--params")
        except click.BadParameter as exc:
            raise click.BadParameter(f"{path}: {exc.message}", param_hint="--params") from None
    return data


def _require_finite(name, *arrays):
    """Refuse to write a curve whose values are not finite (the model left its domain)."""
    import numpy as np

    for a in arrays:
        a = np.asarray(a, dtype=float)
        if not np.all(np.isfinite(a)):
            raise click.ClickException(
                f"the model gave {int(np.sum(~np.isfinite(a)))} non-finite value(s) of {name} "
                "for these parameters; nothing written. Check the parameter values."
            )


def _write_pair(csv_path, write_csv, png_path, write_png):
    """Write the CSV and the PNG: both or neither.

    Each is written to a temporary in its folder (``trispec.atomic.atomic_path``); the
    PNG is renamed into place first, then the CSV; if that second rename fails, the
    PNG is removed again, so a reader never finds one without the other.
    """
    import contextlib

    from trispec.atomic import atomic_path

    png_done = False
    try:
        with atomic_path(csv_path) as tmp_csv:
            write_csv(tmp_csv)
            with atomic_path(png_path) as tmp_png:
                write_png(tmp_png)
            png_done = True
    except BaseException:
        if png_done:
            with contextlib.suppress(OSError):
                png_path.unlink()
        raise


@click.group(name="model")
def model():
    """Run the mixed-lubrication friction model of the thesis (Hertz, EHL, asperities)."""


@model.command(
    name="contact",
    help=(
        "Hertz contact of two ellipsoidal bodies (thesis App. E).\n\n"
        "Radii in metres: 'inf' for a flat direction, negative for a concave surface. "
        "Body 1 is e.g. the wheel (R1X in the rolling direction), body 2 the rail; "
        "with --attack-angle body 2's axes are turned by that angle.\n\n"
        "Prints one JSON object with the keys:\n\n" + _keys_help(CONTACT_KEYS)
    ),
)
@click.option("--r1x", type=float, required=True, help="Radius of body 1 in x (rolling) [m].")
@click.option("--r1y", type=float, required=True, help="Radius of body 1 in y [m].")
@click.option("--r2x", type=float, required=True, help="Radius of body 2 in its x [m].")
@click.option("--r2y", type=float, required=True, help="Radius of body 2 in its y [m].")
@click.option("--load", type=float, required=True, help="Normal load F_N [N].")
@click.option(
    "--reduced-modulus",
    type=float,
    default=None,
    help="Reduced modulus E' [Pa]; default steel on steel, 230.8 GPa.",
)
@click.option(
    "--attack-angle",
    type=float,
    default=0.0,
    show_default=True,
    help="Angle between the principal axes of the bodies [deg].",
)
@click.option(
    "--approximation",
    type=click.Choice(["exact", "reussner"]),
    default="exact",
    show_default=True,
    help="Elliptic integrals exact or as Eq. E.10-E.12.",
)
def contact(r1x, r1y, r2x, r2y, load, reduced_modulus, attack_angle, approximation):
    """Print the Hertz contact as JSON (help text in the decorator)."""
    from trispec.model.contact import STEEL_REDUCED_MODULUS, contact_of_bodies
    from trispec.model.errors import ModelInputError

    e = STEEL_REDUCED_MODULUS if reduced_modulus is None else reduced_modulus
    try:
        c = contact_of_bodies(
            r1x, r1y, r2x, r2y, load, e, math.radians(attack_angle), approximation
        )
    except ModelInputError as exc:
        raise click.BadParameter(str(exc)) from exc
    out = {
        "semi_axis_x_m": float(c.semi_axis_x),
        "semi_axis_y_m": float(c.semi_axis_y),
        "mean_pressure_pa": float(c.mean_pressure),
        "max_pressure_pa": float(c.max_pressure),
        "approach_m": float(c.approach),
        "area_m2": float(c.area),
        "ellipticity_ratio": float(c.ellipticity_ratio),
        "radius_x_m": float(c.radius_x),
        "radius_y_m": float(c.radius_y),
        "ellipse_angle_deg": math.degrees(float(c.ellipse_angle)),
        "normal_load_n": float(load),
        "reduced_modulus_pa": float(e),
        "attack_angle_deg": float(attack_angle),
        "approximation": approximation,
    }
    click.echo(json.dumps(out, indent=2))


CURVE_COLUMNS = {
    "sum_velocity_m_s": "sum velocity v+ [m/s]",
    "slip": "slide-to-roll ratio S = 2|v1 - v2|/(v1 + v2) [-] (Eq. 3.21)",
    "cof": "coefficient of friction f [-] (Eq. 3.31)",
    "separation_ratio": "h_c / sigma, film thickness over roughness deviation [-]",
    "film_thickness_m": "central film thickness h_c [m] (Eq. 3.19)",
    "separation_m": "separation h_s of the surfaces [m]",
    "asperity_load_fraction": "F_C / F_N, load share of the asperities [-]",
    "hydrodynamic_pressure_pa": "P_H = F_H / A_nom [Pa]",
    "friction_boundary_n": "boundary-layer friction force F_f,BL [N] (Eq. 3.29)",
    "friction_hydrodynamic_n": "fluid friction force F_f,EHL [N] (Eq. 3.25)",
}


def _load_parameters(sets, params_file, overrides, load):
    """Merge named sets, a TOML file and KEY=VALUE overrides into one TriboSystem.

    Every value is checked where it is given (the key named): numbers finite, the
    positive quantities > 0, temperatures above absolute zero; ``approximation`` is one
    of its strings.
    """
    from trispec.model.errors import ModelInputError
    from trispec.model.mixed import TriboSystem
    from trispec.model.parameters import merge_parameter_sets

    names = list(sets)
    file_params: dict = {}
    if params_file is not None:
        file_params = _read_params_file(params_file)
        names = list(file_params.pop("sets", [])) + names
    if not names and not file_params:
        names = ["table_3_1"]
    try:
        merged = merge_parameter_sets(*names, file_params)
        given: dict = dict(_parse_override(item) for item in overrides)
        if load is not None:
            _check_value("normal_load", load, where="--load")
            given["normal_load"] = load
        merged = merge_parameter_sets(merged, given)
        return TriboSystem.from_mapping(merged), merged
    except (ModelInputError, ValueError, KeyError, TypeError) as exc:
        if isinstance(exc, click.BadParameter):
            raise
        raise click.BadParameter(str(exc)[:500]) from None


def _provenance(command: str, params: dict) -> list[str]:
    from importlib.metadata import PackageNotFoundError, version

    try:
        ver = version("trispec-process")
    except PackageNotFoundError:  # pragma: no cover - not installed
        ver = "unknown"
    clean = {k: v for k, v in params.items() if k != "source"}
    return [
        f"# trispec-process {ver}: model {command}",
        f"# parameters: {json.dumps(clean, sort_keys=True, default=str)}",
    ]


def _write_curve(state, out_dir, stem, command, params, x_key):
    import csv
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out = Path(out_dir)
    cols = {
        "sum_velocity_m_s": state.sum_velocity,
        "slip": state.slip,
        "cof": state.coefficient_of_friction,
        "separation_ratio": state.separation_ratio,
        "film_thickness_m": state.film_thickness,
        "separation_m": state.separation,
        "asperity_load_fraction": state.load_fraction_asperities,
        "hydrodynamic_pressure_pa": state.hydrodynamic_pressure,
        "friction_boundary_n": state.friction_boundary,
        "friction_hydrodynamic_n": state.friction_hydrodynamic,
    }
    _require_finite("the coefficient of friction", state.coefficient_of_friction)
    csv_path = out / f"{stem}.csv"

    def write_csv(tmp):
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            for line in _provenance(command, params):
                fh.write(line + "\n")
            w = csv.writer(fh)
            w.writerow(list(cols))
            for row in zip(*(np.ravel(c) for c in cols.values()), strict=True):
                w.writerow([f"{float(v):.9g}" for v in row])

    png_path = out / f"{stem}.png"
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    x = np.ravel(cols[x_key])
    ax.plot(x, np.ravel(state.coefficient_of_friction), "k-", label="f")
    ax.set_ylabel("coefficient of friction f [-]")
    ax2 = ax.twinx()
    ax2.plot(x, np.ravel(state.separation_ratio), "b--", label="h_c/sigma")
    ax2.set_ylabel("separation h_c / sigma [-]", color="b")
    if x_key == "sum_velocity_m_s":
        ax.set_xscale("log")
        ax.set_xlabel("sum velocity v+ [m/s]")
        ax2.set_yscale("log")
    else:
        ax.set_xlabel("slip S [-]")
    ax.grid(True, alpha=0.3)
    try:
        with np.errstate(all="ignore"):
            fig.tight_layout()
        _write_pair(
            csv_path, write_csv, png_path, lambda tmp: fig.savefig(tmp, format="png", dpi=120)
        )
    finally:
        plt.close(fig)
    return csv_path, png_path


_COMMON = [
    click.option(
        "--set",
        "sets",
        multiple=True,
        help="Named parameter set (trispec.model.parameters), repeatable, applied in order; "
        "default table_3_1.",
    ),
    click.option(
        "--params",
        "params_file",
        type=click.Path(exists=True, dir_okay=False),
        default=None,
        help="TOML file of TriboSystem keys (SI units); an optional 'sets = [...]' list names "
        "the sets it builds on.",
    ),
    click.option(
        "--set-param",
        "overrides",
        multiple=True,
        metavar="KEY=VALUE",
        help="Override one parameter (SI), repeatable.",
    ),
    click.option(
        "--load", type=float, default=None, help="Normal load F_N [N] (overrides the set)."
    ),
    click.option(
        "--points",
        type=click.IntRange(2, 100_000),
        default=200,
        show_default=True,
        help="Number of curve points.",
    ),
    click.option(
        "--out-dir",
        type=click.Path(file_okay=False),
        required=True,
        help="Folder for <stem>.csv and <stem>.png (written atomically).",
    ),
]


def _common(f):
    for opt in reversed(_COMMON):
        f = opt(f)
    return f


def _columns_help():
    return _keys_help(CURVE_COLUMNS)


@model.command(
    name="stribeck",
    help=(
        "Stribeck curve f(v+) of the mixed-lubrication model (thesis section 3.1) at one slip, "
        "solved in one vectorised call.\n\nWrites <stem>.csv (two '#' provenance lines: "
        "software version and the parameters used; then these columns) and <stem>.png:\n\n"
        + _columns_help()
    ),
)
@_common
@click.option(
    "--v-min", type=float, default=1e-4, show_default=True, help="Lowest sum velocity [m/s]."
)
@click.option(
    "--v-max", type=float, default=100.0, show_default=True, help="Highest sum velocity [m/s]."
)
@click.option(
    "--slip",
    type=click.FloatRange(0, 2),
    default=2.0,
    show_default=True,
    help="Slide-to-roll ratio S [-] (2: simple sliding).",
)
@click.option(
    "--stem",
    default="stribeck",
    show_default=True,
    callback=_check_stem,
    help="Output file name stem (a plain name; the folder is --out-dir).",
)
def stribeck(sets, params_file, overrides, load, points, out_dir, v_min, v_max, slip, stem):
    """Write a Stribeck curve (help text in the decorator)."""
    import numpy as np

    from trispec.model.errors import ConvergenceError, ModelInputError
    from trispec.model.mixed import stribeck_curve

    if not (0 < v_min < v_max and math.isfinite(v_max)):
        raise click.BadParameter(f"Need 0 < --v-min < --v-max, got {v_min} and {v_max}.")
    layer_names, _ = _layer_sets(sets, params_file)
    for name in layer_names:
        click.echo(
            f"note: the Stribeck curve is the isothermal mixed model of chapter 3: the S_0 "
            f"and G' of {name} are not used; `trispec-process model traction --set {name} "
            "--speed-kmh V` runs the chapter-6 forward model (heating, viscoelasticity, "
            "starvation).",
            err=True,
        )
    system, params = _load_parameters(sets, params_file, overrides, load)
    try:
        # NaN/inf of the model are checked before writing; numpy's warnings are noise
        with np.errstate(all="ignore"):
            st = stribeck_curve(system, np.geomspace(v_min, v_max, points), slip)
    except (ModelInputError, ConvergenceError) as exc:
        raise click.ClickException(" ".join(str(exc).split())[:500]) from None
    csv_path, png_path = _write_curve(st, out_dir, stem, "stribeck", params, "sum_velocity_m_s")
    click.echo(f"wrote {csv_path} and {png_path}")


LAYER_CURVE_COLUMNS = {
    "slip_pct": "field creepage 100 (v_wheel - v_train) / v_train [%]",
    "slip": "slide-to-roll ratio S = 2|v1 - v2|/(v1 + v2) [-] (Eq. 3.21)",
    "sum_velocity_m_s": "sum velocity v+ [m/s]",
    "cof": "coefficient of friction f [-] (trispec.model.layer.layer_cof)",
    "film_thickness_m": "central film thickness h_c with the thermal reduction and, with "
    "--set-param oil_inlet_thickness=H, the starvation factor [m] (Eq. 3.4-3.10, 3.38-3.44; "
    "empty for a BL layer)",
}

#: Wheels the layer curves run on (``--wheel``).
WHEELS = ("measuring", "s1002")

#: Train speed of chapter 6 (Fig. 6.4-6.7, 7.6: v_train = 22 m/s) [km/h], for the help.
CHAPTER_6_SPEED_KMH = 22.0 * 3.6


def _layer_sets(sets, params_file):
    """Names of chapter-6 layers (``model.parameters.LAYERS`` with a rheology) among the sets."""
    from trispec.model.parameters import LAYERS

    names = list(sets)
    if params_file is not None:
        names = list(_read_params_file(params_file)["sets"]) + names
    return [n for n in names if n in LAYERS and n != "table_7_1"], names


def _layer_rheology(names, all_names, params_file, overrides):
    """The LayerRheology of one chapter-6 set, with TOML keys and KEY=VALUE overrides."""
    import dataclasses

    from trispec.model.layer import LayerRheology, RheologyError
    from trispec.model.parameters import parameter_set

    if len(names) != 1 or len(all_names) != 1:
        raise click.BadParameter(
            f"A chapter-6 layer ({', '.join(names)}) is a complete rheology on the wheel-rail "
            f"contact: give exactly one layer set and no other set (got {', '.join(all_names)}); "
            "change its values with --set-param KEY=VALUE, the contact with --wheel and --load.",
            param_hint="--set",
        )
    base = parameter_set(names[0])
    source = base.pop("source", "")
    model = (
        "bl" if "boundary_friction" in base else "maxwell" if "shear_modulus" in base else "eyring"
    )
    given: dict = {}
    if params_file is not None:
        given = _read_params_file(params_file)
        given.pop("sets", None)
        for k in _DOC_KEYS:
            given.pop(k, None)
    for item in overrides:
        key, _, value = item.partition("=")
        if key.strip() == "oil_inlet_thickness" and value.strip().lower() in ("none", "flooded"):
            given["oil_inlet_thickness"] = None  # fully flooded, the default
            continue
        key, value = _parse_override(item)
        given[key] = value
    fields = {f.name for f in dataclasses.fields(LayerRheology)} - {"model"}
    bad = sorted(set(given) - fields - {"model"})
    if bad:
        raise click.BadParameter(
            f"Unknown parameter(s) {', '.join(bad)} for layer {names[0]}. Allowed values are "
            f"{', '.join(sorted(fields | {'model'}))}."
        )
    model = str(given.pop("model", model))
    vals = {}
    for k, v in given.items():
        try:
            vals[k] = v if k == "heating" or v is None else float(v)
        except (TypeError, ValueError) as exc:
            raise click.BadParameter(
                f"{k} of layer {names[0]} must be a number (SI units), got {v!r}.",
                param_hint="--set-param",
            ) from exc
        _check_value(k, vals[k])
    try:
        keep = {k: v for k, v in base.items() if k in fields and v is not None}
        rh = LayerRheology(model=model, **{**keep, **vals})
    except (RheologyError, ValueError, TypeError) as exc:
        raise click.BadParameter(str(exc)[:500]) from None
    return rh, source


def _layer_traction(
    layer_names,
    all_names,
    params_file,
    overrides,
    load,
    points,
    out_dir,
    sum_velocity,
    speed_kmh,
    slip_pct_max,
    wheel,
    lateral_shift,
    ambient_temperature,
    stem,
):
    """The layer path of ``traction``: the inversion's forward model on a wheel."""
    import csv
    import dataclasses
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from trispec.model.errors import ConvergenceError, ModelInputError
    from trispec.model.layer import layer_film_thickness, measuring_contact, operating_points
    from trispec.model.parameters import TRISPEC_WHEEL
    from trispec.model.scaling import predict_traction_curve
    from trispec.model.wheel import FULL_SIZE_WHEEL_LOAD, s1002_uic60_contact

    rh, source = _layer_rheology(layer_names, all_names, params_file, overrides)
    if speed_kmh is None and sum_velocity is None:
        raise click.BadParameter(
            "A layer curve needs the train speed: give --speed-kmh (chapter 6 ran at "
            f"22 m/s = {CHAPTER_6_SPEED_KMH:.1f} km/h) or --sum-velocity (v+ = 2 v_train).",
            param_hint="--speed-kmh",
        )
    if speed_kmh is None:
        speed_kmh = sum_velocity / 2.0 * 3.6
    if not (0 < speed_kmh <= 500):
        raise click.BadParameter(
            f"The train speed must be in (0, 500] km/h, got {speed_kmh} km/h.",
            param_hint="--speed-kmh",
        )
    if ambient_temperature is not None and not (
        math.isfinite(ambient_temperature) and ambient_temperature > -273.15
    ):
        raise click.BadParameter(
            f"must be a finite temperature above absolute zero (-273.15 degC), got "
            f"{ambient_temperature!r}.",
            param_hint="--ambient-temperature",
        )
    if load is not None:
        _check_value("normal_load", load, where="--load")
    try:
        with np.errstate(all="ignore"):  # non-finite results are refused below
            if wheel == "s1002":
                fn = FULL_SIZE_WHEEL_LOAD if load is None else load
                contact = s1002_uic60_contact(lateral_shift, fn)
            else:
                fn = TRISPEC_WHEEL.normal_load if load is None else load
                contact = measuring_contact(None, fn)
            sp = np.linspace(0.0, slip_pct_max, points)
            f = predict_traction_curve(
                rh, sp, speed_kmh, contact, inlet_temperature=ambient_temperature
            )
            _, s, vp = operating_points(sp, speed_kmh)
            if rh.model == "bl":
                h = np.full_like(sp, np.nan)
            else:
                r = rh
                if ambient_temperature is not None:
                    from trispec.model.layer import inlet_viscosity_at

                    r = rh.replace(
                        viscosity=float(inlet_viscosity_at(rh, ambient_temperature)),
                        inlet_temperature=float(ambient_temperature),
                    )
                h = layer_film_thickness(
                    contact,
                    vp,
                    s,
                    r.viscosity,
                    r.pressure_viscosity_index,
                    r.inlet_temperature,
                    r.temperature_viscosity_index,
                    r.heating,
                    oil_inlet_thickness=r.oil_inlet_thickness,
                )
    except (ModelInputError, ConvergenceError) as exc:
        raise click.ClickException(" ".join(str(exc).split())[:500]) from None
    _require_finite("the coefficient of friction", f)
    params = {
        "layer": layer_names[0],
        "layer_source": source,
        # the values the model uses (NaN: not used by this model; inf G': Eyring)
        **{
            k: v
            for k, v in dataclasses.asdict(rh).items()
            if not (isinstance(v, float) and not np.isfinite(v))
        },
        "speed_kmh": float(speed_kmh),
        "wheel": wheel,
        "lateral_shift_mm": lateral_shift if wheel == "s1002" else None,
        "normal_load": float(contact.normal_load),
        "mean_pressure_pa": float(contact.mean_pressure),
        "radius_x": float(contact.radius_x),
        "radius_y": float(contact.radius_y),
        "ambient_temperature": ambient_temperature,
        "forward_model": "trispec.model.layer.layer_cof (full film, as the inversion)",
    }
    out = Path(out_dir)
    cols = {"slip_pct": sp, "slip": s, "sum_velocity_m_s": vp, "cof": f, "film_thickness_m": h}
    csv_path = out / f"{stem}.csv"

    def write_csv(tmp):
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            for line in _provenance("traction", params):
                fh.write(line + "\n")
            w = csv.writer(fh)
            w.writerow(list(cols))
            for row in zip(*(np.ravel(c) for c in cols.values()), strict=True):
                w.writerow(["" if not np.isfinite(v) else f"{float(v):.9g}" for v in row])

    png_path = out / f"{stem}.png"
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(sp, f, "k-", label=layer_names[0])
    ax.set_xlabel("slip [%]")
    ax.set_ylabel("coefficient of friction f [-]")
    ax.set_title(
        f"{layer_names[0]} ({rh.model}), {speed_kmh:.1f} km/h, {contact.normal_load:.0f} N, "
        f"{wheel} wheel",
        fontsize=9,
    )
    ax.grid(True, alpha=0.3)
    try:
        fig.tight_layout()
        _write_pair(
            csv_path, write_csv, png_path, lambda tmp: fig.savefig(tmp, format="png", dpi=120)
        )
    finally:
        plt.close(fig)
    return csv_path, png_path


@model.command(
    name="traction",
    help=(
        "Traction curve f(S) at one speed, solved in one vectorised call.\n\n"
        "With a chapter-6 layer (--set table_6_2_h1, table_6_2_h2, table_6_3_l1/l2/l3, "
        "table_6_4_ref, table_6_4_ex) the curve is the forward model of the rheology "
        "inversion (trispec.model.layer.layer_cof: BL, or full-film Eyring / "
        "Maxwell-Eyring with frictional heating and S_0, G' for Table 6.4, and a "
        "starved inlet with --set-param oil_inlet_thickness=H [m], Eq. 3.42-3.44; "
        "default fully flooded) on the "
        "measuring wheel (--load default 1200 N) or the full-size S1002 wheel on UIC60 "
        "(--wheel s1002, default 90 kN), against field slip 0..--slip-pct-max at "
        "--speed-kmh; layer values are changed with --set-param (e.g. "
        "shear_modulus=45e6, temperature_viscosity_index=1, heating=false, "
        "oil_inlet_thickness=2e-6) and "
        "--ambient-temperature moves the inlet viscosity (Eq. 3.37, Fig. 7.6). It writes "
        "<stem>.csv (two '#' provenance lines, then these columns) and <stem>.png:\n\n"
        + _keys_help(LAYER_CURVE_COLUMNS)
        + "\n\nOtherwise the mixed-lubrication model (thesis section 3.1.6.2) at "
        "--sum-velocity, 0..--slip-max slide-to-roll ratio; <stem>.csv has these "
        "columns:\n\n" + _columns_help()
    ),
)
@_common
@click.option(
    "--sum-velocity",
    type=float,
    default=None,
    help="Sum velocity v+ [m/s] (mixed model: required; layer: v_train = v+/2).",
)
@click.option(
    "--slip-max",
    type=click.FloatRange(0, 2, min_open=True),
    default=2.0,
    show_default=True,
    help="Largest slide-to-roll ratio [-] (mixed model).",
)
@click.option(
    "--speed-kmh",
    type=float,
    default=None,
    help=f"Train speed [km/h] of a layer curve (chapter 6: {CHAPTER_6_SPEED_KMH:.1f}).",
)
@click.option(
    "--slip-pct-max",
    type=click.FloatRange(0, 100, min_open=True),
    default=15.0,
    show_default=True,
    help="Largest field slip of a layer curve [%].",
)
@click.option(
    "--wheel",
    type=click.Choice(WHEELS),
    default="measuring",
    show_default=True,
    help="Layer curve on the measuring wheel or the full-size S1002 wheel on UIC60.",
)
@click.option(
    "--lateral-shift",
    type=click.IntRange(-5, 3),
    default=0,
    show_default=True,
    help="Lateral shift of the wheelset [mm] (Table 2.1 row) for --wheel s1002.",
)
@click.option(
    "--ambient-temperature",
    type=float,
    default=None,
    help="Ambient temperature [degC] of a layer curve (default: the layer's own, 10).",
)
@click.option(
    "--stem",
    default="traction",
    show_default=True,
    callback=_check_stem,
    help="Output file name stem (a plain name; the folder is --out-dir).",
)
def traction(
    sets,
    params_file,
    overrides,
    load,
    points,
    out_dir,
    sum_velocity,
    slip_max,
    speed_kmh,
    slip_pct_max,
    wheel,
    lateral_shift,
    ambient_temperature,
    stem,
):
    """Write a traction curve (help text in the decorator)."""
    import numpy as np

    from trispec.model.errors import ConvergenceError, ModelInputError
    from trispec.model.mixed import traction_curve

    layer_names, all_names = _layer_sets(sets, params_file)
    if layer_names:
        csv_path, png_path = _layer_traction(
            layer_names,
            all_names,
            params_file,
            overrides,
            load,
            points,
            out_dir,
            sum_velocity,
            speed_kmh,
            slip_pct_max,
            wheel,
            lateral_shift,
            ambient_temperature,
            stem,
        )
        click.echo(f"wrote {csv_path} and {png_path}")
        return
    if sum_velocity is None:
        raise click.BadParameter(
            "The mixed-model traction curve needs --sum-velocity [m/s].",
            param_hint="--sum-velocity",
        )
    if not (sum_velocity > 0 and math.isfinite(sum_velocity)):
        raise click.BadParameter(f"--sum-velocity must be positive [m/s], got {sum_velocity}.")
    system, params = _load_parameters(sets, params_file, overrides, load)
    try:
        with np.errstate(all="ignore"):
            st = traction_curve(system, np.linspace(0.0, slip_max, points), sum_velocity)
    except (ModelInputError, ConvergenceError) as exc:
        raise click.ClickException(" ".join(str(exc).split())[:500]) from None
    csv_path, png_path = _write_curve(st, out_dir, stem, "traction", params, "slip")
    click.echo(f"wrote {csv_path} and {png_path}")
