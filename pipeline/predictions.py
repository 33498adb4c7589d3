"""Predictions for trains from measured curves and their rheology (thesis 5.4.2.1, 7.2.2, 7.3.2).

:func:`predictions_table` is pure: it takes the classifier (contract B.1), the
``rheology.csv`` rows (``trispec.pipeline.rheology.rheology_table``) and the
representative fits (Table 5.5 rows) and returns one long table, the rows of
``predictions.csv`` (:data:`PREDICTION_COLUMNS`).  Its sections:

``curve``
    Per subject (a valid measured curve, a representative curve, an inverted
    rheology) and per ``source``: the key points ``f_max``, ``slip_at_f_max_pct``,
    ``f_at_1_pct``, ``f_at_5_pct``, ``f_at_15_pct`` and the braking gains
    ``gain_5_vs_15`` (moving the WSP set point from 15 % to 5 %) and
    ``gain_opt_vs_15`` (to the optimum slip), ``trispec.model.wheel.braking_gain``.
``braking``
    The same quantities per class, per night and for the campaign: ``value`` is the
    median, ``q25`` / ``q75`` the quartiles (the spread), ``n`` the number of subjects.
``detection``
    Low-friction detection at 1 % slip (section 7.3.2.2): the COF at 1 % of the
    measured fits separates ``low`` from not-low curves at the threshold that
    minimises the balanced error (mean of miss and false-alarm rates; a plain
    error count would favour calling everything not-low when low curves are few):
    the threshold, the confusion table (``true_low``, ``false_low``,
    ``missed_low``, ``true_not_low``), the rates and the AUC; per class the median
    COF at 1 %.  The classes themselves come from the COF at half the largest slip
    (Table 5.3), so this measures how well a 1 % probe reproduces that class, not
    the truth of a slippery track.
``temperature``
    Per Eyring / Maxwell-Eyring rheology: the relative change of the maximum COF at
    5 and 15 degC against 10 degC (Fig. 7.6, ``trispec.model.scaling``), on the
    measuring wheel at the curve's load and speed, with the ``S_0`` used in
    ``note`` and the ``value`` of quantity ``s0``.

Sources: ``measured_fit`` (Eq. 5.2 through the measured curve, closed form, i.e. the
measuring wheel as measured), ``measuring_wheel`` (the rheology's forward model on
the measuring wheel at the curve's load: how well the rheology carries the curve)
and ``full_size`` (the same rheology under the S1002 wheel on UIC60,
``trispec.model.wheel``, at the curve's speed).  Braking uses the traction side: the
fits and the model are odd in slip.

Units (column ``unit``): ``%`` for slips, ``1`` for dimensionless COF, gains and
rates, ``curves`` for counts; temperatures in degC.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from trispec.model.film import roelands_viscosity_thermal
from trispec.model.layer import (
    LayerRheology,
    RheologyError,
    measuring_contact,
)
from trispec.model.parameters import TRISPEC_WHEEL
from trispec.model.wheel import (
    braking_gain,
    layers_cof,
    lognormal_key_points,
    s1002_uic60_contact,
    traction_key_points,
)

from .stats import valid_mask

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "CURVE_QUANTITIES",
    "PREDICTION_COLUMNS",
    "PREDICTION_SLIP_PCT",
    "TEMPERATURES_C",
    "detection_threshold",
    "predictions_table",
    "rheology_from_row",
]

#: Columns of ``predictions.csv``.
PREDICTION_COLUMNS = (
    "section",
    "scope",
    "id",
    "friction_class",
    "night",
    "source",
    "quantity",
    "value",
    "q25",
    "q75",
    "n",
    "unit",
    "note",
)

#: Quantities of the ``curve`` and ``braking`` sections, with their units.
CURVE_QUANTITIES = {
    "f_max": "1",
    "slip_at_f_max_pct": "%",
    "f_at_1_pct": "1",
    "f_at_5_pct": "1",
    "f_at_15_pct": "1",
    "gain_5_vs_15": "1",
    "gain_opt_vs_15": "1",
}

#: Slips [%] on which a rheology's curve is evaluated for its key points (the key
#: points refine the maximum by a parabola in ln S: on 80 points the maximum of the
#: Table 6.4 layer is within 0.1 % of a 4000-point grid, tests/test_predictions.py).
PREDICTION_SLIP_PCT = np.geomspace(0.05, 20.0, 80)
PREDICTION_SLIP_PCT.setflags(write=False)

#: Ambient temperatures of the temperature section [degC]; the reference is 10 degC.
TEMPERATURES_C = (5.0, 15.0)
REFERENCE_TEMPERATURE_C = 10.0


def rheology_from_row(row) -> LayerRheology | None:
    """The :class:`~trispec.model.layer.LayerRheology` of one ``rheology.csv`` row.

    Parameters
    ----------
    row : mapping
        A row of ``rheology_table`` (``model``, ``f_c``, ``s_ep_pct``,
        ``eyring_stress_pa``, ``viscosity_pa_s``, ``pressure_viscosity_index``,
        ``temperature_viscosity_index``, ``shear_modulus_pa``, ``inlet_temperature_c``).

    Returns
    -------
    LayerRheology or None
        ``None`` for ``model = none`` or parameters the model cannot run with (the
        inversion fits with frictional heating on, so ``heating`` is on).
    """
    model = str(row.get("model", "none"))

    def g(k, default=np.nan):
        try:
            v = float(row.get(k, default))
        except (TypeError, ValueError):
            return default
        return v if np.isfinite(v) else default

    try:
        if model == "bl":
            return LayerRheology(
                model="bl",
                boundary_friction=g("f_c"),
                elastic_plastic_slip=g("s_ep_pct") / 100.0,
            )
        if model in ("eyring", "maxwell"):
            return LayerRheology(
                model=model,
                eyring_stress=g("eyring_stress_pa"),
                viscosity=g("viscosity_pa_s"),
                pressure_viscosity_index=g("pressure_viscosity_index"),
                temperature_viscosity_index=g("temperature_viscosity_index"),
                shear_modulus=g("shear_modulus_pa", np.inf) if model == "maxwell" else np.inf,
                inlet_temperature=g("inlet_temperature_c", 10.0),
            )
    except RheologyError:
        return None
    return None


def detection_threshold(f1, is_low):
    """Best threshold on the COF at 1 % slip to call a curve low, and its confusion table.

    Parameters
    ----------
    f1 : array_like
        ``(n,)`` COF at 1 % slip [-] (finite).
    is_low : array_like of bool
        ``(n,)`` the curve is of class ``low``.

    Returns
    -------
    dict
        ``threshold`` (call low where ``f1 < threshold``), ``true_low``,
        ``false_low``, ``missed_low``, ``true_not_low`` (counts), ``miss_rate``
        (low called not-low / low), ``false_alarm_rate`` (not-low called low /
        not-low), ``balanced_error`` (their mean), ``error_rate`` (all errors / n)
        and ``auc`` (probability that a low curve has a smaller ``f1`` than a not-low
        one, ties half).  NaN threshold and rates when one of the two groups is empty.

    Notes
    -----
    Candidate thresholds are the midpoints between consecutive distinct values (and
    one beyond each end); the one with the smallest balanced error wins (the lowest
    such threshold on ties).  Vectorised over the candidates (a cumulative count on
    the sorted values).
    """
    f = np.asarray(f1, dtype=float)
    low = np.asarray(is_low, dtype=bool)
    n_low, n_not = int(low.sum()), int((~low).sum())
    out = dict(
        threshold=np.nan,
        true_low=0,
        false_low=0,
        missed_low=n_low,
        true_not_low=n_not,
        miss_rate=np.nan,
        false_alarm_rate=np.nan,
        balanced_error=np.nan,
        error_rate=np.nan,
        auc=np.nan,
    )
    if n_low == 0 or n_not == 0:
        return out
    u = np.unique(f)
    cand = np.concatenate([[u[0] - 1.0], 0.5 * (u[1:] + u[:-1]), [u[-1] + 1.0]])
    fl = np.sort(f[low])
    fn = np.sort(f[~low])
    tp = np.searchsorted(fl, cand, side="left")  # low with f < threshold
    fp = np.searchsorted(fn, cand, side="left")
    miss = 1.0 - tp / n_low
    fa = fp / n_not
    ber = 0.5 * (miss + fa)
    i = int(np.argmin(ber))
    # AUC by ranks (Mann-Whitney), ties count half
    less = np.searchsorted(fn, fl, side="right") - np.searchsorted(fn, fl, side="left")
    greater = n_not - np.searchsorted(fn, fl, side="right")
    auc = float((greater.sum() + 0.5 * less.sum()) / (n_low * n_not))
    out.update(
        threshold=float(cand[i]),
        true_low=int(tp[i]),
        false_low=int(fp[i]),
        missed_low=int(n_low - tp[i]),
        true_not_low=int(n_not - fp[i]),
        miss_rate=float(miss[i]),
        false_alarm_rate=float(fa[i]),
        balanced_error=float(ber[i]),
        error_rate=float((n_low - tp[i] + fp[i]) / (n_low + n_not)),
        auc=auc,
    )
    return out


def _with_gains(k: dict) -> dict:
    k = dict(k)
    k["gain_5_vs_15"] = braking_gain(k["f_at_5_pct"], k["f_at_15_pct"])
    k["gain_opt_vs_15"] = braking_gain(k["f_max"], k["f_at_15_pct"])
    return k


def _night_of(curve_id: str) -> str:
    parts = str(curve_id).split("/")
    return parts[0] if len(parts) == 3 and parts[0] not in ("class", "representative") else ""


def _num(df, col, default=np.nan):
    import pandas as pd

    if col not in df:
        return np.full(len(df), default, dtype=float)
    return pd.to_numeric(df[col], errors="coerce").to_numpy(float)


def predictions_table(
    classifier: pd.DataFrame,
    rheology: pd.DataFrame | None = None,
    representative_fits: pd.DataFrame | None = None,
    *,
    calibration=None,
    full_size_contact=None,
    full_size_note: str | None = None,
    slip_pct=PREDICTION_SLIP_PCT,
) -> pd.DataFrame:
    """Predictions for trains: full-size traction, braking, detection, temperature.

    No file is read or written.

    Parameters
    ----------
    classifier : pandas.DataFrame
        Contract B.1 (``curve_id``, ``night``, ``valid``, ``friction_class``,
        ``fit_a``, ``fit_b``, ``fit_c``); rows that are not valid or lack a finite fit
        are left out.
    rheology : pandas.DataFrame, optional
        ``rheology.csv`` rows (``trispec.pipeline.rheology.rheology_table``); rows
        with ``model = none`` are left out (their reason is in ``rheology.csv``).
    representative_fits : pandas.DataFrame, optional
        Table 5.5 rows (``representative``, ``friction_class``, ``a``, ``b``, ``c``).
    calibration : Calibration or MeasuringWheel, optional
        The measuring wheel (default the thesis wheel), for the ``measuring_wheel``
        source and the temperature section.
    full_size_contact : MeasuringContact, optional
        Default :func:`trispec.model.wheel.s1002_uic60_contact` (centred wheelset,
        90 kN per wheel).
    full_size_note : str, optional
        Describes ``full_size_contact`` in the ``note`` column.
    slip_pct : array_like
        Slips on which a rheology's curve is sampled [%] (must reach 15 %).

    Returns
    -------
    pandas.DataFrame
        :data:`PREDICTION_COLUMNS`, sections ``curve``, ``braking``, ``detection``,
        ``temperature`` (module docstring).
    """
    import pandas as pd

    rows: list[dict] = []
    sp = np.asarray(slip_pct, dtype=float)
    fs_contact = s1002_uic60_contact() if full_size_contact is None else full_size_contact
    if full_size_note is None:
        full_size_note = (
            f"S1002 on UIC60, {fs_contact.normal_load / 1e3:.0f} kN per wheel, "
            f"p_m {fs_contact.mean_pressure / 1e6:.0f} MPa"
            + (" (centred wheelset, Table 2.1 dy = 0)" if full_size_contact is None else "")
        )

    # subjects of the curve section: (scope, id, class, night, source, keypoints, note)
    subjects: list[tuple] = []

    # measured fits of valid curves
    df = classifier
    if len(df):
        ok = np.array(valid_mask(df), bool) if "valid" in df else np.ones(len(df), bool)
        a, b, c = (_num(df, k) for k in ("fit_a", "fit_b", "fit_c"))
        ok = ok & np.isfinite(a) & np.isfinite(b) & np.isfinite(c) & (c > 0)
        sub = df[ok]
        k = _with_gains(lognormal_key_points(a[ok], b[ok], c[ok]))
        cls = sub["friction_class"].astype(str).to_numpy() if "friction_class" in sub else None
        night = (
            sub["night"].astype(str).to_numpy()
            if "night" in sub
            else np.array([_night_of(x) for x in sub["curve_id"]])
        )
        for j, cid in enumerate(sub["curve_id"].astype(str).to_numpy()):
            subjects.append(
                (
                    "curve",
                    cid,
                    "" if cls is None else cls[j],
                    night[j],
                    "measured_fit",
                    {q: k[q][j] for q in k},
                    "Eq. 5.2 fit of the measured curve",
                )
            )
    # representative fits (Table 5.5)
    if representative_fits is not None and len(representative_fits):
        rf = representative_fits
        k = _with_gains(lognormal_key_points(_num(rf, "a"), _num(rf, "b"), _num(rf, "c")))
        for j, (_, r) in enumerate(rf.iterrows()):
            subjects.append(
                (
                    "representative",
                    f"representative/{r['representative']}",
                    str(r.get("friction_class", "")),
                    "",
                    "measured_fit",
                    {q: k[q][j] for q in k},
                    "Eq. 5.2 representative curve (Table 5.5)",
                )
            )
    # rheology rows: forward model on the measuring wheel and on the full-size wheel
    temperature_rows: list[dict] = []
    if rheology is not None and len(rheology):
        rh_rows = [(r, rheology_from_row(r)) for _, r in rheology.iterrows()]
        rh_rows = [(r, x) for r, x in rh_rows if x is not None]
        if rh_rows:
            speed = np.array([float(r["speed_kmh"]) for r, _ in rh_rows])
            load = np.array(
                [
                    float(r["normal_load_n"])
                    if np.isfinite(float(r.get("normal_load_n", np.nan)))
                    else TRISPEC_WHEEL.normal_load
                    for r, _ in rh_rows
                ]
            )
            base = measuring_contact(calibration, TRISPEC_WHEEL.normal_load)
            mcs = [base.with_load(fn) for fn in load]
            layers = [x for _, x in rh_rows]
            f_mw = layers_cof(layers, sp, speed, mcs)
            f_fs = layers_cof(layers, sp, speed, fs_contact)
            k_mw = _with_gains(traction_key_points(sp, f_mw))
            k_fs = _with_gains(traction_key_points(sp, f_fs))
            for j, (r, x) in enumerate(rh_rows):
                scope = str(r.get("kind", "curve"))
                cid = str(r["curve_id"])
                what = f"{x.model} rheology at {speed[j]:.1f} km/h"
                subjects.append(
                    (
                        scope,
                        cid,
                        str(r.get("friction_class", "")),
                        _night_of(cid),
                        "measuring_wheel",
                        {q: k_mw[q][j] for q in k_mw},
                        f"measuring wheel {load[j]:.0f} N; {what}",
                    )
                )
                subjects.append(
                    (
                        scope,
                        cid,
                        str(r.get("friction_class", "")),
                        _night_of(cid),
                        "full_size",
                        {q: k_fs[q][j] for q in k_fs},
                        f"{full_size_note}; {what}",
                    )
                )
            temperature_rows = _temperature_rows(rh_rows, layers, speed, mcs, sp)

    for scope, cid, cls, night, source, kp, note in subjects:
        for q, unit in CURVE_QUANTITIES.items():
            rows.append(
                dict(
                    section="curve",
                    scope=scope,
                    id=cid,
                    friction_class=cls,
                    night=night,
                    source=source,
                    quantity=q,
                    value=float(kp[q]),
                    n=1,
                    unit=unit,
                    note=note,
                )
            )
    rows += _aggregate_rows(subjects)
    rows += _detection_rows(subjects)
    rows += temperature_rows
    return pd.DataFrame(rows, columns=list(PREDICTION_COLUMNS))


def _aggregate_rows(subjects) -> list[dict]:
    """Median and quartiles of the curve quantities per class, night and campaign."""
    out = []
    curves = [s for s in subjects if s[0] == "curve"]
    for source in ("measured_fit", "measuring_wheel", "full_size"):
        sel = [s for s in curves if s[4] == source]
        if not sel:
            continue
        cls = np.array([s[2] for s in sel])
        night = np.array([s[3] for s in sel])
        groups = [("campaign", "all", np.ones(len(sel), bool), "", "")]
        groups += [("class", c, cls == c, c, "") for c in sorted(set(cls)) if c]
        groups += [("night", n, night == n, "", n) for n in sorted(set(night)) if n]
        for q, unit in CURVE_QUANTITIES.items():
            v = np.array([float(s[5][q]) for s in sel])
            for scope, gid, m, c, n in groups:
                x = v[m & np.isfinite(v)]
                if not x.size:
                    continue
                q25, med, q75 = np.percentile(x, [25, 50, 75])
                out.append(
                    dict(
                        section="braking",
                        scope=scope,
                        id=gid,
                        friction_class=c,
                        night=n,
                        source=source,
                        quantity=q,
                        value=med,
                        q25=q25,
                        q75=q75,
                        n=x.size,
                        unit=unit,
                        note="median and quartiles over the curves",
                    )
                )
    return out


def _detection_rows(subjects) -> list[dict]:
    sel = [s for s in subjects if s[0] == "curve" and s[4] == "measured_fit" and s[2]]
    if not sel:
        return []
    f1 = np.array([float(s[5]["f_at_1_pct"]) for s in sel])
    cls = np.array([s[2] for s in sel])
    ok = np.isfinite(f1)
    d = detection_threshold(f1[ok], cls[ok] == "low")
    note = (
        "COF at 1 % slip of the Eq. 5.2 fits; low = class low (COF at half the largest "
        "slip < 0.07); threshold minimising the balanced error; call low where f < threshold"
    )
    units = dict(
        threshold="1",
        true_low="curves",
        false_low="curves",
        missed_low="curves",
        true_not_low="curves",
        miss_rate="1",
        false_alarm_rate="1",
        balanced_error="1",
        error_rate="1",
        auc="1",
    )
    out = [
        dict(
            section="detection",
            scope="campaign",
            id="all",
            friction_class="",
            night="",
            source="measured_fit",
            quantity=q,
            value=float(d[q]),
            n=int(ok.sum()),
            unit=units[q],
            note=note,
        )
        for q in units
    ]
    for c in sorted(set(cls[ok])):
        x = f1[ok & (cls == c)]
        q25, med, q75 = np.percentile(x, [25, 50, 75])
        out.append(
            dict(
                section="detection",
                scope="class",
                id=c,
                friction_class=c,
                night="",
                source="measured_fit",
                quantity="f_at_1_pct",
                value=med,
                q25=q25,
                q75=q75,
                n=x.size,
                unit="1",
                note="median and quartiles of the COF at 1 % slip",
            )
        )
    return out


def _temperature_rows(rh_rows, layers, speed, contacts, sp) -> list[dict]:
    """Relative change of f_max at 5 / 15 degC against 10 degC per EHL rheology (Fig. 7.6)."""
    idx = [j for j, x in enumerate(layers) if x.model in ("eyring", "maxwell")]
    if not idx:
        return []
    temps = np.array([REFERENCE_TEMPERATURE_C, *TEMPERATURES_C])
    batch, v, cs = [], [], []
    for j in idx:
        x = layers[j]
        eta = roelands_viscosity_thermal(
            0.0,
            temps,
            x.viscosity,
            x.inlet_temperature,
            x.pressure_viscosity_index,
            x.temperature_viscosity_index,
        )
        for t, e in zip(temps, np.atleast_1d(eta), strict=True):
            batch.append(x.replace(viscosity=float(e), inlet_temperature=float(t)))
            v.append(speed[j])
            cs.append(contacts[j])
    f = layers_cof(batch, sp, np.array(v), cs).reshape(len(idx), temps.size, sp.size)
    peak = np.max(np.abs(f), axis=-1)
    change = peak[:, 1:] / peak[:, :1] - 1.0
    out = []
    for i, j in enumerate(idx):
        r, x = rh_rows[j]
        cid = str(r["curve_id"])
        g = f", G' {x.shear_modulus / 1e6:.3g} MPa" if x.model == "maxwell" else ", Eyring (no G')"
        s0_status = str(r.get("temperature_viscosity_index_status", "") or "")
        note = (
            f"S_0 = {x.temperature_viscosity_index:.3g}"
            + (f" ({s0_status})" if s0_status else "")
            + f"{g}; max COF against {REFERENCE_TEMPERATURE_C:g} degC; measuring wheel "
            f"{contacts[j].normal_load:.0f} N, {speed[j]:.1f} km/h; inlet viscosity by Eq. 3.37"
        )
        base = dict(
            section="temperature",
            scope=str(r.get("kind", "curve")),
            id=cid,
            friction_class=str(r.get("friction_class", "")),
            night=_night_of(cid),
            source="measuring_wheel",
            n=1,
            note=note,
        )
        out.append(dict(base, quantity="s0", value=x.temperature_viscosity_index, unit="1"))
        for t, ch in zip(TEMPERATURES_C, change[i], strict=True):
            out.append(dict(base, quantity=f"change_at_{t:g}c", value=float(ch), unit="1"))
    return out
