"""The campaign stage: which curves are inverted, and the table of their rheology.

:func:`rheology_table` is the stage (pure: curves come through ``load_curve``, the
table is returned).  The rows are the ``rheology.csv`` of the output contract.

The end of this module holds the stage's file access, kept here for one release and
to be moved to the caller (the curve TSV reader beside ``reports.curves``'s writer;
the table is written by ``reports.rheology_table``): :func:`read_curve_tsv`,
:func:`tsv_curve_loader` and :func:`rheology_stage`, the old entry point that reads the
curves and ``representative_fits.csv`` from ``OUT`` and writes ``rheology.csv``.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from trispec.atomic import atomic_open
from trispec.ingest.curves import CurveFileError, read_curve_tsv  # noqa: F401 (re-export)
from trispec.model.empirical import lognormal_traction
from trispec.model.layer import DEFAULT_INLET_TEMPERATURE, DEFAULT_VISCOSITY, RheologyError
from trispec.model.parameters import TRISPEC_WHEEL

from ..stats import valid_mask
from .invert import _invert_many, fit_class
from .prepare import MIN_SLIP_PCT
from .result import InversionResult

if TYPE_CHECKING:  # pandas is imported when a table is built (keeps CLI start-up fast)
    import pandas as pd

__all__ = [
    "STAGE_COLUMNS",
    "STAGE_PARAMETERS",
    "read_curve_tsv",
    "result_row",
    "rheology_stage",
    "rheology_table",
    "tsv_curve_loader",
]

#: Leading columns of ``rheology.csv`` (then values, ``_se`` and ``_status`` per parameter).
STAGE_COLUMNS = (
    "kind",
    "curve_id",
    "friction_class",
    "representative",
    "speed_kmh",
    "normal_load_n",
    "model",
    "reason",
    "rms",
    "bic",
    "n_points",
    "converged",
    "message",
)

#: Parameters written to ``rheology.csv`` (value, ``_se``, ``_status``), in this order.
STAGE_PARAMETERS = (
    "f_c",
    "s_ep_pct",
    "eyring_stress_pa",
    "viscosity_pa_s",
    "pressure_viscosity_index",
    "temperature_viscosity_index",
    "shear_modulus_pa",
    "shear_modulus_app_j_pa",
    "apparent_viscosity_pa_s",
    "tangent_eyring_stress_pa",
    "tangent_viscosity_pa_s",
    "inlet_temperature_c",
)

#: Train speed [km/h] of a representative curve whose class has no valid curve.
NOMINAL_SPEED_KMH = 80.0

#: Slips [%] at which a representative curve (Eq. 5.2) is evaluated for the inversion.
REPRESENTATIVE_SLIP_PCT = np.linspace(0.05, 15.0, 300)
REPRESENTATIVE_SLIP_PCT.setflags(write=False)


def result_row(res: InversionResult, **ident) -> dict:
    """One ``rheology.csv`` row from an inversion result."""
    row = {k: ident.get(k) for k in STAGE_COLUMNS[:6]}
    row.update(
        model=res.model,
        reason=res.reason,
        rms=res.rms,
        bic=res.bic,
        n_points=res.n_points,
        converged=res.converged,
        message=res.message,
    )
    for p in STAGE_PARAMETERS:
        row[p] = res.values.get(p, np.nan)
        row[f"{p}_se"] = res.errors.get(p, np.nan)
        row[f"{p}_status"] = res.status.get(p, "")
    return row


def _not_invertible(message) -> InversionResult:
    return InversionResult(model="none", rheology=None, message=message, reason="not invertible")


def _representative_fits(classifier):
    """Table 5.5 rows computed from the classifier (empty, with a warning, if it cannot)."""
    import pandas as pd

    # pandas and the representative curves only when a table is built (CLI start-up)
    from ..representative import representative_curves

    try:
        return representative_curves(classifier)[1] if len(classifier) else pd.DataFrame()
    except (KeyError, ValueError) as exc:  # too few or incomplete rows
        warnings.warn(f"rheology: no representative curves ({exc})", stacklevel=3)
        return pd.DataFrame()


def rheology_table(
    classifier: pd.DataFrame,
    load_curve: Callable[[str], tuple[np.ndarray, np.ndarray] | None],
    calibration=None,
    *,
    model: str = "auto",
    representative_fits: pd.DataFrame | None = None,
    min_slip_pct: float = MIN_SLIP_PCT,
    mapper=None,
    progress: Callable[[int, int], None] | None = None,
    workers: int | None = None,
) -> pd.DataFrame:
    """Invert the representative curves of every class and every valid low curve.

    No file is read or written: the curves come from ``load_curve``.

    Parameters
    ----------
    classifier : pandas.DataFrame
        The classifier table (contract B.1) with ``curve_id``, ``valid``,
        ``friction_class``, ``train_speed_kmh`` and ``normal_force_n`` (without that
        column the nominal 1.2 kN of
        :data:`~trispec.model.parameters.TRISPEC_WHEEL` is used); a curve without a
        positive speed or load gets a ``model = none`` row.
    load_curve : callable
        ``curve_id -> (slip_pct, cof)`` of a valid low curve; ``None``, or an
        ``OSError``, ``LookupError`` or ``ValueError`` (``RheologyError``), gives a
        ``model = none`` row "curve not readable", and so do arrays that are not
        numbers.  A load below
        :data:`~trispec.pipeline.rheology.invert.MIN_NORMAL_LOAD_N`, a curve with too
        few distinct slip bins for the model
        (:func:`~trispec.pipeline.rheology.invert.bins_needed`) and a fit the model
        refuses give ``model = none`` rows too, the reason saying which.
    calibration : Calibration or MeasuringWheel, optional
        Measuring wheel and rail of every curve (default: the thesis wheel); the
        load is the curve's own.
    model : str
        As :func:`~trispec.pipeline.rheology.invert.invert_curve`.
    representative_fits : pandas.DataFrame, optional
        Table 5.5 rows (``representative``, ``friction_class``, ``a``, ``b``, ``c``);
        default computed from ``classifier`` with
        :func:`trispec.pipeline.representative.representative_curves` (none, with a
        warning, where it cannot).
    min_slip_pct : float
        See :func:`~trispec.pipeline.rheology.prepare.prepare_curve`.
    mapper : callable, optional
        As :func:`~trispec.pipeline.rheology.invert.invert_many` (the per-curve fits
        on a process pool or cluster); default the builtin ``map``.
    progress : callable, optional
        ``progress(done, total)``: called with ``(0, n)`` before and ``(n, n)`` after
        the ``n`` curve inversions.
    workers : int, optional
        Processes or workers behind ``mapper`` (default its ``workers`` attribute, if
        any): the parts are a multiple of it
        (:func:`~trispec.pipeline.rheology.invert.invert_many`).

    Returns
    -------
    pandas.DataFrame
        One row per inverted curve (:data:`STAGE_COLUMNS`, then value, ``_se`` and
        ``_status`` of each of :data:`STAGE_PARAMETERS`).  ``kind``: ``class`` (one
        row, ``curve_id = class/low``: the low class as one layer, a joint fit of its
        curves, :func:`~trispec.pipeline.rheology.invert.fit_class`),
        ``representative`` (Eq. 5.2 through the Table 5.5 parameters on 0.05-15 %
        slip, at the median speed and load of the class's valid curves) and ``curve``
        (each valid low curve).  Row order: the class row, the inverted curves
        (representative first), then the curves that could not be inverted.
    """
    import pandas as pd

    df = classifier
    valid = valid_mask(df) if "valid" in df else np.ones(len(df), bool)
    cls = df["friction_class"].astype(str).to_numpy()
    speed = pd.to_numeric(df.get("train_speed_kmh"), errors="coerce").to_numpy(float)
    if "normal_force_n" in df:
        load = pd.to_numeric(df["normal_force_n"], errors="coerce").to_numpy(float)
    else:
        load = np.full(len(df), TRISPEC_WHEEL.normal_load)
    jobs = []  # (ident, slip_pct, cof)
    rows = []

    def job(sp, f, v, fn, **ident):
        if not (np.isfinite(v) and v > 0 and np.isfinite(fn) and fn > 0):
            res = _not_invertible(f"no positive train speed ({v} km/h) or normal load ({fn} N)")
            rows.append(result_row(res, speed_kmh=v, normal_load_n=fn, **ident))
            return
        jobs.append((dict(ident, speed_kmh=float(v), normal_load_n=float(fn)), sp, f))

    fits = _representative_fits(df) if representative_fits is None else representative_fits
    grid = REPRESENTATIVE_SLIP_PCT
    for _, rep in fits.iterrows():
        k = valid & (cls == str(rep["friction_class"]))
        # the class's median speed and load; the nominal 80 km/h, 1.2 kN if none
        v = float(np.nanmedian(speed[k])) if k.any() else NOMINAL_SPEED_KMH
        fn = float(np.nanmedian(load[k])) if k.any() else TRISPEC_WHEEL.normal_load
        f = lognormal_traction(grid, float(rep["a"]), float(rep["b"]), float(rep["c"]))
        job(
            grid,
            f,
            v,
            fn,
            kind="representative",
            curve_id=f"representative/{rep['representative']}",
            friction_class=rep["friction_class"],
            representative=rep["representative"],
        )
    for i in np.nonzero(valid & (cls == "low"))[0]:
        cid = str(df["curve_id"].iloc[i])
        ident = dict(kind="curve", curve_id=cid, friction_class="low", representative="")
        try:
            curve = load_curve(cid)
            if curve is None:
                raise LookupError(f"no curve {cid}")
            sp, f = curve
        except (OSError, LookupError, RheologyError, ValueError) as exc:
            res = _not_invertible(f"curve not readable: {exc}")
            rows.append(result_row(res, speed_kmh=speed[i], normal_load_n=load[i], **ident))
            continue
        job(sp, f, speed[i], load[i], **ident)
    if progress is not None:
        progress(0, len(jobs))
    results, detail = (
        _invert_many(
            [(sp, f) for _, sp, f in jobs],
            speed_kmh=[j[0]["speed_kmh"] for j in jobs],
            normal_load=[j[0]["normal_load_n"] for j in jobs],
            model=model,
            calibration=calibration,
            viscosity=DEFAULT_VISCOSITY,
            inlet_temperature=DEFAULT_INLET_TEMPERATURE,
            side="traction",
            min_slip_pct=min_slip_pct,
            max_points=60,
            mapper=mapper,
            workers=workers,
        )
        if jobs
        else ([], {})
    )
    if progress is not None:
        progress(len(jobs), len(jobs))
    rows = [result_row(r, **j[0]) for j, r in zip(jobs, results, strict=True)] + rows
    # the low class as one layer: a joint fit of its invertible curves, started from
    # their own BL and Eyring fits (those of the inversion above)
    members = [
        i
        for i, (j, r) in enumerate(zip(jobs, results, strict=True))
        if j[0]["kind"] == "curve" and r.model != "none"
    ]
    if members:
        prepared = [detail[i][0] for i in members]
        contacts = [detail[i][1] for i in members]
        fits = ([detail[i][2] for i in members], [detail[i][3] for i in members])
        sp_ = [jobs[i][0]["speed_kmh"] for i in members]
        fn_ = [jobs[i][0]["normal_load_n"] for i in members]
        try:
            res = fit_class(prepared, sp_, contacts, fits=fits)
        except (RheologyError, ValueError, ArithmeticError) as exc:
            res = _not_invertible(str(exc))
        rows.insert(
            0,
            result_row(
                res,
                kind="class",
                curve_id="class/low",
                friction_class="low",
                representative="",
                speed_kmh=float(np.median(sp_)),
                normal_load_n=float(np.median(fn_)),
            ),
        )
    cols = list(STAGE_COLUMNS) + [
        f"{p}{s}" for p in STAGE_PARAMETERS for s in ("", "_se", "_status")
    ]
    return pd.DataFrame(rows, columns=cols)


# --------------------------------------------------------------------------- file access
# The stage's only file access, kept for one release: to move to the caller.


def tsv_curve_loader(out_dir) -> Callable[[str], tuple[np.ndarray, np.ndarray]]:
    """Loader ``curve_id -> (slip_pct, cof)`` reading ``OUT/<night>/<run>/curves/<seq>.tsv``.

    The file read of the stage (:func:`read_curve_tsv`), to be moved to the caller:
    :func:`rheology_table` itself takes any ``load_curve``.
    """
    out = Path(out_dir)

    def load(curve_id):
        night, run, seq = str(curve_id).split("/")
        return read_curve_tsv(out / night / run / "curves" / f"{int(seq):04d}.tsv")

    return load


def rheology_stage(
    out_dir,
    classifier_df,
    curves_loader=None,
    calibration=None,
    *,
    model="auto",
    representative_fits=None,
    write=True,
    min_slip_pct=MIN_SLIP_PCT,
    mapper=None,
):
    """:func:`rheology_table` reading its inputs from and writing to ``OUT`` (old API).

    Kept for one release so that ``pipeline.runner`` works unchanged; new code calls
    :func:`rheology_table` and writes with ``trispec.reports.rheology_table``.

    Parameters
    ----------
    out_dir : path
        The campaign output directory; ``rheology.csv`` is written there (atomically).
    classifier_df : pandas.DataFrame
        As ``classifier`` of :func:`rheology_table`.
    curves_loader : callable, optional
        ``curve_id -> (slip_pct, cof)``; default :func:`tsv_curve_loader` on ``out_dir``.
    calibration : Calibration, optional
        Measuring wheel and rail (default: the thesis wheel).
    model : str
        As :func:`~trispec.pipeline.rheology.invert.invert_curve`.
    representative_fits : pandas.DataFrame, optional
        Table 5.5 rows; default ``OUT/representative_fits.csv`` if present, else
        computed (:func:`rheology_table`).
    write : bool
        Write ``OUT/rheology.csv``.
    min_slip_pct, mapper
        As :func:`rheology_table`.

    Returns
    -------
    pandas.DataFrame
        The table of :func:`rheology_table`.
    """
    import pandas as pd

    out = Path(out_dir)
    loader = tsv_curve_loader(out) if curves_loader is None else curves_loader
    fits = representative_fits
    if fits is None and (out / "representative_fits.csv").exists():
        fits = pd.read_csv(out / "representative_fits.csv")
    table = rheology_table(
        classifier_df,
        loader,
        calibration,
        model=model,
        representative_fits=fits,
        min_slip_pct=min_slip_pct,
        mapper=mapper,
    )
    if write:
        _write_rheology_csv(out / "rheology.csv", table)
    return table


def _write_rheology_csv(path, table) -> None:
    """``rheology.csv`` as ``trispec.reports.rheology_table.write_rheology_table`` writes it.

    The old entry point's one write, byte for byte that writer's (atomic, comma
    separated, LF, floats ``%.6g``; a test holds the two equal); pipeline does not
    import reports, so it goes with :func:`rheology_stage`.
    """
    with atomic_open(path, "w") as fh:
        table.to_csv(fh, index=False, lineterminator="\n", float_format="%.6g")
