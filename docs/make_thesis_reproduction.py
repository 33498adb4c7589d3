"""Print docs/thesis-reproduction.md: the chapter-6/7 numbers of the thesis beside ours.

    .venv/bin/python docs/make_thesis_reproduction.py > docs/thesis-reproduction.md

Every "ours" value is computed here from the package (nothing is typed in but the
thesis' own numbers); the inversions call the current ``trispec.pipeline.rheology``
API (``invert_curve``), so the page must be regenerated whenever the inversion
changes.  An inversion that fails is reported as failed, with its message.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from trispec.model.contact import load_for_mean_pressure
from trispec.model.empirical import lognormal_traction
from trispec.model.layer import LayerRheology, layer_cof, measuring_contact
from trispec.model.parameters import TABLE_5_1
from trispec.model.scaling import temperature_sensitivity
from trispec.model.wheel import (
    TABLE_2_2,
    braking_gain,
    lognormal_key_points,
    s1002_uic60_contact,
    s1002_uic60_hertz,
    traction_key_points,
)

#: Thesis Table 5.5 (Eq. 5.2 fits of the representative curves).
TABLE_5_5 = {
    "High 1": (0.37, 0.98, 7.58),
    "High 2": (0.30, 1.03, 4.98),
    "High 3": (0.18, 1.28, 6.19),
    "Medium": (0.11, 1.05, 5.94),
    "Low": (0.065, 0.83, 5.16),
}
#: Chapter 6 operating point: F_N = 1200 N, v_train = 22 m/s.
SPEED_KMH = 22.0 * 3.6
LOAD_N = 1200.0
#: Slips of a representative curve handed to the inversion (as rheology_table does).
GRID = np.linspace(0.05, 15.0, 300)

ROWS: list[tuple[str, str, str, str, str]] = []


def row(item, thesis, ours, verdict, why=""):
    """One row of the page."""
    ROWS.append((item, thesis, ours, verdict, why))


def pct(x):
    """A relative change as a signed percentage."""
    return f"{100 * x:+.1f} %"


def close(ours, thesis, rel):
    """'agrees' within ``rel`` of the thesis value, else 'differs'."""
    return "agrees" if abs(ours - thesis) <= rel * abs(thesis) else "differs"


def pp_verdict(changes, thesis=(0.25, -0.21), tol=0.015):
    """Verdict on the Fig. 7.6 changes (5 degC, 15 degC) within ``tol`` (1.5 points)."""
    ok = [abs(c - t) <= tol for c, t in zip(changes, thesis, strict=True)]
    if all(ok):
        return "agrees"
    if not any(ok):
        return "differs"
    return "5 °C agrees, 15 °C differs" if ok[0] else "15 °C agrees, 5 °C differs"


def fig_6_12_verdict(f_max, slip_at_max, tol=(0.1, 0.2)):
    """Verdict on the peak of the Ref forward curve against the Low curve of Table 5.5."""
    a, b, _ = TABLE_5_5["Low"]
    want = (a, math.exp(b))  # Eq. 5.2: the maximum a at slip exp(b)
    ok_f = abs(f_max / want[0] - 1) < tol[0]
    ok_s = abs(slip_at_max / want[1] - 1) < tol[1]
    if ok_f and ok_s:
        return "agrees"
    if ok_f:
        return f"f_max agrees ({pct(f_max / want[0] - 1)}), slip at f_max differs"
    if ok_s:
        return "slip at f_max agrees, f_max differs"
    return "differs"


def invert(name, model):
    """invert_curve on a Table 5.5 curve; (result or None, seconds, error text)."""
    from trispec.pipeline.rheology import invert_curve

    a, b, c = TABLE_5_5[name]
    f = lognormal_traction(GRID, a, b, c)
    t = time.perf_counter()
    try:
        r = invert_curve(GRID, f, model=model, speed_kmh=SPEED_KMH, normal_load=LOAD_N)
    except Exception as exc:  # noqa: BLE001 - the page reports any failure
        return None, time.perf_counter() - t, f"{type(exc).__name__}: {exc}"
    return r, time.perf_counter() - t, ""


def fmt_val(r, key, scale=1.0, spec="{:.3g}"):
    """A fitted value with its standard error and status."""
    v = r.values.get(key, float("nan"))
    se = r.errors.get(key, float("nan"))
    st = r.status.get(key, "")
    if not np.isfinite(v):
        return "-"
    s = spec.format(v / scale)
    if np.isfinite(se):
        s += " ± " + spec.format(se / scale)
    return s + (f" ({st})" if st else "")


def chapter_2_and_5():
    """The contact and curve numbers the predictions build on."""
    for dy in (3, 0):
        a, b, p0 = TABLE_2_2[dy]
        c = s1002_uic60_hertz(dy)
        ours = (float(c.semi_axis_x), float(c.semi_axis_y), float(c.max_pressure))
        tols = (0.02, 0.02, 0.013)
        ok = all(abs(o / t - 1) < tol for o, t, tol in zip(ours, (a, b, p0), tols, strict=True))
        row(
            f"Table 2.2, Δy = {dy} mm: a, b, p0 of S1002 on UIC60 (90 kN)",
            f"{a * 1e3:.1f} mm, {b * 1e3:.1f} mm, {p0 / 1e6:.0f} MPa",
            f"{ours[0] * 1e3:.2f} mm, {ours[1] * 1e3:.2f} mm, {ours[2] / 1e6:.0f} MPa",
            "agrees" if ok else "differs",
            "the full-size contact of the predictions (Δy = 0: centred wheelset); the "
            "thesis used the Reussner approximations; p0 +0.6 to +1 % for E = 210 GPa, "
            "ν = 0.3 (thesis-notes)",
        )
    rw, rwy, fn = TABLE_5_1[0]
    from trispec.model.contact import combined_radii

    rx, ry = combined_radii(rw, rwy, np.inf, 0.3)
    f_ours = float(load_for_mean_pressure(rx, ry, 750e6))
    row(
        "Table 5.1 row 1: load of the 475 mm flat wheel for p_m = 750 MPa",
        f"{fn:.0f} N",
        f"{f_ours:.0f} N",
        close(f_ours, fn, 0.01),
        "Table 5.1's full-size wheel (flat profile, rail crown 300 mm) differs from the "
        "S1002 contact of chapter 2, which at 90 kN and Δy = 0 has p_m = "
        f"{s1002_uic60_contact().mean_pressure / 1e6:.0f} MPa",
    )
    slips = {k: math.exp(v[1]) for k, v in TABLE_5_5.items()}
    over = [k for k, s in slips.items() if s >= 3.0]
    row(
        "5.4.8: the slip at the maximum COF is below 3 % in all classes",
        "< 3 %",
        ", ".join(f"{k} {s:.2f} %" for k, s in slips.items()),
        "differs" if over else "agrees",
        f"exp(b) of Table 5.5; {', '.join(over)} peaks above 3 % (Table 5.4 prints 3.00 for "
        "High 3: the modes of single curves, not the fit)"
        if over
        else "",
    )


#: Table 6.4 Ref: (result key, thesis value, label, scale for the page, unit).
REF_PARAMS = (
    ("eyring_stress_pa", 18.5e6, "τ0", 1e6, " MPa"),
    ("pressure_viscosity_index", 0.465, "z", 1.0, ""),
    ("temperature_viscosity_index", 2.0, "S_0", 1.0, ""),
    ("shear_modulus_pa", 45e6, "G'", 1e6, " MPa"),
)


def ref_verdict(r, how):
    """Verdict and explanation of one Ref inversion, from what the result itself reports.

    A parameter counts as reproduced only if it is identified (status ``fitted``) and
    Table 6.4's value lies in its 95 % interval (``r.intervals``, else +- 1.96 SE); a
    value close to the table but not identified is reported as such: a 95 % interval
    spanning decades contains anything.
    """
    if r is None:
        return "failed", ""
    if r.model != "maxwell":
        return (
            f"differs (model: {r.model}, the thesis: Maxwell-Eyring)",
            f"auto's reason: {r.reason}",
        )
    parts = []
    for key, want, label, scale, unit in REF_PARAMS:
        v = r.values.get(key, np.nan)
        se = r.errors.get(key, np.nan)
        lo, hi = r.intervals.get(key, (v - 1.96 * se, v + 1.96 * se))
        within = np.isfinite(lo) and np.isfinite(hi) and lo <= want <= hi
        txt = f"{label} {100 * (v / want - 1):+.0f} %"
        if r.status.get(key) != "fitted":
            txt += (
                f" (not identified; 95 % interval {lo / scale:.3g} to {hi / scale:.3g}{unit})"
            )
        else:
            txt += (
                f" (identified; table value {'in' if within else 'outside'} its 95 % "
                f"interval {lo / scale:.3g} to {hi / scale:.3g}{unit})"
            )
        parts.append(txt)
    corr = {k: v for k, v in (r.correlation or {}).items() if abs(v) >= 0.95}
    why = []
    if corr:
        lab = {key: label for key, _, label, _, _ in REF_PARAMS}
        pairs = ", ".join(
            "/".join(lab.get(p, p) for p in k.split("/")) + f" {v:+.3f}" for k, v in corr.items()
        )
        why.append(
            f"On one curve the parameters are nearly collinear (correlations with "
            f"|ρ| >= 0.95: {pairs}), so the fit can land near the table without "
            "identifying the values."
        )
    if r.profile:
        d, t = r.profile.get("delta_rss_over_s2"), r.profile.get("threshold")
        if d is not None and t is not None:
            why.append(
                f"G' against the Eyring limit: ΔRSS/s² = {d:.1f} "
                f"({'>' if d > t else '<='} {t:.2f}, the 95 % profile threshold)."
            )
    if how.endswith("auto"):
        bic = {m: c.get("bic") for m, c in (r.criteria or {}).items()}
        if bic:
            why.append(
                "auto chose maxwell; BIC "
                + ", ".join(f"{m} {b:.1f}" for m, b in bic.items() if b is not None)
                + "."
            )
    return "; ".join(parts), " ".join(why)


def starvation_row():
    """Section 3.3.2 (Fig. 3.28, 3.30) with the chapter-6 Ref layer: the starved inlet."""
    from trispec.model.film import moes_numbers, roelands_pressure_viscosity_coefficient
    from trispec.model.layer import layer_film_thickness, operating_points

    ref = LayerRheology.from_parameter_set("table_6_4_ref")
    mc = measuring_contact(None, LOAD_N)
    _, s, vp = operating_points(GRID, SPEED_KMH)

    def curve(h_oil):
        r = ref.replace(oil_inlet_thickness=h_oil)
        f = layer_cof(r, GRID, SPEED_KMH, mc)
        h = layer_film_thickness(
            mc, vp, s, r.viscosity, r.pressure_viscosity_index, r.inlet_temperature,
            r.temperature_viscosity_index, r.heating, oil_inlet_thickness=h_oil,
        )
        return f, h

    f0, h0 = curve(None)
    out = [f"flooded: h_c {h0.min() * 1e6:.1f}-{h0.max() * 1e6:.1f} µm, f_max {f0.max():.4f}"]
    rises, capped = True, True
    for h_oil in (2e-6, 1e-6):
        f, h = curve(h_oil)
        rises &= bool(np.all(f >= f0))
        capped &= bool(np.all(h <= h_oil))
        out.append(
            f"h_oil {h_oil * 1e6:.0f} µm: h_c {h.min() * 1e6:.2f}-{h.max() * 1e6:.2f} µm, "
            f"f_max {f.max():.4f} ({pct(f.max() / f0.max() - 1)}), f(15 %) "
            f"{pct(f[-1] / f0[-1] - 1)}"
        )
    alpha = roelands_pressure_viscosity_coefficient(ref.viscosity, ref.pressure_viscosity_index)
    n = moes_numbers(LOAD_N, vp, ref.viscosity, alpha, mc.radius_x, mc.reduced_modulus)
    sml = np.sqrt(n.m / n.l)
    row(
        "3.3.2 / Fig. 3.28, 3.30: a starved inlet raises the EHL COF, the film held at the "
        "oil supply (ours: Table 6.4 Ref on the measuring wheel, 1200 N, 22 m/s)",
        "(qualitative, Table 3.1 system)",
        "; ".join(out),
        "agrees (direction)" if rises and capped else "differs",
        "`model traction --set table_6_4_ref --set-param oil_inlet_thickness=2e-6`: Eq. 3.42 "
        "with the γ-th root of Chevalier et al. (the printed square root would take the film "
        "of a flooded contact to zero for γ > 2), γ of Eq. 3.44 at the inlet viscosity; "
        f"here sqrt(M/L) = {sml.min():.2f}-{sml.max():.2f}, below the 1-16 Eq. 3.44 was "
        "fitted to (an extrapolation). r' = h_oil / h_cff against the heated flooded film "
        "(C h_iso, Eq. 3.38): the thesis does not give the order of the two factors; this "
        "one keeps the starved film at the supply (model.layer.layer_film_thickness)",
    )


def chapter_6():
    """Tables 6.2-6.4, Fig. 6.5, App. J, Fig. 6.12."""
    # Table 6.2: the BL fits (H1, H2 are single measured curves of Fig. 6.3/6.4; the
    # nearest representative curves are High 1 and High 2).
    for name, label, fc, sep in (("High 1", "H1", 0.42, 0.34), ("High 2", "H2", 0.22, 0.55)):
        r, _, err = invert(name, "bl")
        ours = (
            f"f_C {fmt_val(r, 'f_c')}, S_ep {fmt_val(r, 's_ep_pct')} %"
            if r is not None
            else f"inversion failed: {err}"
        )
        row(
            f"Table 6.2 {label}: f_C, S_ep [%] (ours: BL fit of the {name} curve of Table 5.5)",
            f"{fc}, {sep}",
            ours,
            "not comparable",
            f"{label} is a single measured curve (Fig. 6.4), not the Table 5.5 {name} curve; "
            "Eq. 5.2 falls after its maximum while a BL curve stays at f_C, so the BL fit "
            "of a Table 5.5 curve is a compromise",
        )
    # forward: a BL layer's plateau
    h1 = LayerRheology.from_parameter_set("table_6_2_h1")
    f15 = float(layer_cof(h1, 15.0, SPEED_KMH, measuring_contact(None, LOAD_N)))
    row(
        "Table 6.2 H1 forward: f at 15 % slip (model traction --set table_6_2_h1)",
        "f_C = 0.42 (plateau of Fig. 6.4)",
        f"{f15:.4f}",
        close(f15, 0.42, 0.01),
        "Eq. 3.29 with F_C = F_N: the plateau is f_C past a few S_ep",
    )
    # Table 6.3 L1 / Fig. 6.5: tangent method
    r_m, dt_m, err_m = invert("Low", "maxwell")
    r_a, dt_a, err_a = invert("Low", "auto")
    tangent = None
    if r_m is not None:
        tangent = (
            r_m.values.get("tangent_eyring_stress_pa", np.nan),
            r_m.values.get("tangent_viscosity_pa_s", np.nan),
        )
    if tangent is None or not np.isfinite(tangent[0]):
        try:
            from trispec.pipeline.rheology import eyring_tangent, shear_stress_and_rate

            a, b, c = TABLE_5_5["Low"]
            tau, gd = shear_stress_and_rate(
                GRID,
                lognormal_traction(GRID, a, b, c),
                SPEED_KMH,
                measuring_contact(None, LOAD_N),
            )[:2]
            t = eyring_tangent(tau, gd)
            tangent = (t.eyring_stress, t.apparent_viscosity)
        except Exception as exc:  # noqa: BLE001
            tangent = (np.nan, np.nan)
            print(f"tangent method failed: {exc}", file=sys.stderr)
    row(
        "Fig. 6.5 / Table 6.3 L1: Eyring stress by the tangent method",
        "15.7 MPa",
        f"{tangent[0] / 1e6:.1f} MPa (on the Low curve of Table 5.5)",
        "not comparable",
        "L1 is a single measured curve of Fig. 6.3, not given as numbers; the Low "
        "representative curve is the nearest published curve",
    )
    row(
        "Fig. 6.5: apparent viscosity by the tangent method",
        "1×10^6 Pa s",
        f"{tangent[1]:.2g} Pa s",
        "agrees" if 0.5 < tangent[1] / 1e6 < 2.0 else "differs",
        "Eq. 4.4 lost its logarithm in the OCR; with tau_0 asinh(...) ~ tau_0 ln(2 eta "
        "gammadot / tau_0) the crossing gives eta = tau_0 / (2 gammadot_0); 1e6 is not "
        "reproduced on any reading (thesis-notes)",
    )
    # Table 6.4 Ref
    for r, _, err, how in (
        (r_m, dt_m, err_m, "--model maxwell"),
        (r_a, dt_a, err_a, "--model auto"),
    ):
        if r is None:
            ours = f"inversion failed: {err}"
        else:
            ours = (
                f"model {r.model}; τ0 {fmt_val(r, 'eyring_stress_pa', 1e6)} MPa, "
                f"z {fmt_val(r, 'pressure_viscosity_index')}, "
                f"S_0 {fmt_val(r, 'temperature_viscosity_index')}, "
                f"G' {fmt_val(r, 'shear_modulus_pa', 1e6)} MPa; η0 fixed "
                f"{r.values.get('viscosity_pa_s', float('nan')):.2g} Pa s"
            )
        verdict, why = ref_verdict(r, how)
        row(
            f"Table 6.4 Ref (inverting the Low curve of Table 5.5, {how}, 1200 N, 22 m/s)",
            "τ0 18.5 MPa, η0 0.6 Pa s, z 0.465, S_0 2.0, G' 45 MPa",
            ours,
            verdict,
            "Ref is stated to be the Low representative curve; η0 and z enter a single "
            "curve only together (the inversion fixes η0 = 0.6 Pa s). " + why,
        )
    if r_m is not None:
        gj = r_m.values.get("shear_modulus_app_j_pa", np.nan)
        row(
            "6.2.3.2 / App. J: G' of Ref",
            "45 MPa",
            f"{gj / 1e6:.1f} MPa (App. J estimate in the maxwell fit)",
            close(gj, 45e6, 0.1) if np.isfinite(gj) else "not computed",
            "the fit's App. J starting value, from the initial slope of the Eq. 5.2 curve "
            "and the sum velocity (next row: the thesis' own inputs); App. J takes the "
            "stress at the contact exit, Eq. 6.17 averages over the ellipse (a factor "
            "3π/4, docs/thesis-findings.md), so the fitted G' need not equal it",
        )
    # App. J with the thesis' own inputs: Table 5.4's slope at zero slip of Low
    from trispec.model.film import central_film_thickness, roelands_pressure_viscosity_coefficient
    from trispec.model.viscoelastic import shear_modulus_from_slope_pct

    mc = measuring_contact(None, LOAD_N)
    alpha = roelands_pressure_viscosity_coefficient(0.6, 0.465)
    gj = {}
    for vp in (22.0, 44.0):
        h = central_film_thickness(
            LOAD_N, vp, 0.6, alpha, mc.radius_x, mc.radius_y, mc.reduced_modulus
        )
        gj[vp] = float(shear_modulus_from_slope_pct(0.07, mc.mean_pressure, h, mc.semi_axis_x))
    row(
        "6.2.3.2 / App. J: G' of Ref from Table 5.4's slope at zero slip (0.07 per %)",
        "45 MPa",
        f"{gj[22.0] / 1e6:.1f} MPa with U_Σ = v_train (22 m/s); {gj[44.0] / 1e6:.1f} MPa "
        "with v+ = 44 m/s",
        close(gj[22.0], 45e6, 0.15),
        "the thesis does not say which velocity it used; only the train speed comes near "
        "45 MPa. The App. J estimate inside the fit (row above) uses the initial slope of "
        "the Eq. 5.2 curve, which is steeper than Table 5.4's slope (0.64-0.81 of it, "
        "docs/thesis-findings.md), hence larger",
    )
    # Fig. 6.12: Table 6.4 Ref forward against the Low curve
    ref = LayerRheology.from_parameter_set("table_6_4_ref")
    f_ref = layer_cof(ref, GRID, SPEED_KMH, measuring_contact(None, LOAD_N))
    f_low = lognormal_traction(GRID, *TABLE_5_5["Low"])
    rms = float(np.sqrt(np.mean((f_ref - f_low) ** 2)))
    row(
        "Fig. 6.12: Table 6.4 Ref (G' 45 MPa) forward against the Low curve",
        "'good agreement'",
        f"f_max {f_ref.max():.4f} at {GRID[f_ref.argmax()]:.2f} % against 0.065 at "
        f"{math.exp(0.83):.2f} %; RMS difference {rms:.4f}",
        fig_6_12_verdict(f_ref.max(), float(GRID[f_ref.argmax()])),
        "the thesis gives no number; the forward model of the inversion with the table's "
        "parameters. The peak sits at a smaller slip than the Eq. 5.2 curve's exp(b)",
    )
    starvation_row()


def chapter_7():
    """Fig. 7.6 and section 7.3.2."""
    ref = LayerRheology.from_parameter_set("table_6_4_ref")
    res = {}
    for s0 in (2.0, 1.0):
        for heating in (True, False):
            t = temperature_sensitivity(
                ref.replace(temperature_viscosity_index=s0, heating=heating),
                speed_kmh=SPEED_KMH,
            )
            res[(s0, heating)] = (float(t.relative_change[0]), float(t.relative_change[2]))
    at1 = temperature_sensitivity(ref, slip_pct=[1.0], speed_kmh=SPEED_KMH).relative_change
    c2 = res[(2.0, True)]
    c1 = res[(1.0, True)]
    row(
        "7.2.2 / Fig. 7.6: f at 5 °C and 15 °C against 10 °C (Table 6.4 Ref, S_0 = 2 of the "
        "table, G' 45 MPa, 1200 N, 22 m/s)",
        "+25 %, -21 %",
        f"{pct(c2[0])}, {pct(c2[1])}",
        pp_verdict(c2),
        f"the same drop read against the 15 °C curve is f(10)/f(15) - 1 = "
        f"{pct(1 / (1 + c2[1]) - 1)}: the +25 % may be the 10 → 15 °C change taken on the "
        "other base. Ours is the change of the maximum COF; at 1 % slip it is "
        f"{pct(at1[0])}, {pct(at1[2])}",
    )
    row(
        "Fig. 7.6 caption: the same with S_0 = 1",
        "+25 %, -21 %",
        f"{pct(c1[0])}, {pct(c1[1])}",
        pp_verdict(c1),
        "caption (S_0 = 1) against Table 6.4 (S_0 = 2): the text says the Table 6.4 "
        "parameters are used, and S_0 = 2 comes close; we use the table",
    )
    iso = res[(2.0, False)]
    row(
        "Fig. 7.6 without frictional heating (S_0 = 2)",
        "+25 %, -21 %",
        f"{pct(iso[0])}, {pct(iso[1])}",
        pp_verdict(iso),
        "7.2.2 calls combining viscoelasticity with the heating model 'further research', "
        "but the isothermal model does not give the thesis numbers either",
    )
    # braking gain
    kp = {k: lognormal_key_points(*v) for k, v in TABLE_5_5.items()}
    gains = {k: float(braking_gain(v["f_at_5_pct"], v["f_at_15_pct"])) for k, v in kp.items()}
    inside = [k for k, g in gains.items() if 0.295 <= g <= 0.405]
    row(
        "7.3.2.1: braking gain of a WSP at 5 % instead of 15 % (Eq. 5.2, Table 5.5)",
        "30-40 %",
        ", ".join(f"{k} {pct(g)}" for k, g in gains.items()),
        f"agrees for {', '.join(inside)}" if inside else "differs",
        "|f(5 %)| / |f(15 %)| - 1 on the representative curves; the low curves fall faster "
        "past the maximum, so the gain is largest where friction is lowest",
    )
    gopt = {k: float(braking_gain(v["f_max"], v["f_at_15_pct"])) for k, v in kp.items()}
    row(
        "7.3.2.1: gain at the optimum slip instead of 15 %",
        "(not given)",
        ", ".join(f"{k} {pct(g)}" for k, g in gopt.items()),
        "ours only",
        "the upper limit of any set point",
    )
    # full-size predictions of the Low layer
    sp = np.geomspace(0.05, 20.0, 400)
    k_mw = traction_key_points(sp, layer_cof(ref, sp, SPEED_KMH, measuring_contact(None, LOAD_N)))
    k_fs = traction_key_points(sp, layer_cof(ref, sp, SPEED_KMH, s1002_uic60_contact()))
    row(
        "5.4.2.1: the Low layer (Table 6.4 Ref) under a full-size S1002 wheel, 90 kN, 22 m/s",
        "(Fig. 5.12: only Stribeck curves of the Table 3.1 system)",
        f"f_max {float(k_fs['f_max']):.4f} at {float(k_fs['slip_at_f_max_pct']):.2f} %, "
        f"f(15 %) {float(k_fs['f_at_15_pct']):.4f}; measuring wheel "
        f"{float(k_mw['f_max']):.4f} at {float(k_mw['slip_at_f_max_pct']):.2f} %",
        "ours only",
        f"p_m {s1002_uic60_contact().mean_pressure / 1e6:.0f} MPa on the full-size wheel "
        f"against {measuring_contact(None, LOAD_N).mean_pressure / 1e6:.0f} MPa: a lower "
        "pressure-viscosity and a larger, hotter contact; the thesis designed the "
        "measuring wheel for the p_m = 750 MPa of Table 5.1's flat 475 mm wheel",
    )
    f1 = {k: float(v["f_at_1_pct"]) for k, v in kp.items()}
    row(
        "7.3.2.2: the COF differs significantly between classes at 1 % slip",
        "(qualitative)",
        ", ".join(f"{k} {v:.3f}" for k, v in f1.items()),
        "agrees" if f1["Low"] < min(v for k, v in f1.items() if k != "Low") else "differs",
        "on the representative curves; the field confusion table is in predictions.csv "
        "(section detection) of a processed campaign",
    )


def main():
    """Print the page."""
    chapter_2_and_5()
    chapter_6()
    chapter_7()
    print("# The thesis' chapter-6/7 numbers beside ours")
    print()
    print(
        "Generated by `docs/make_thesis_reproduction.py` (do not edit by hand: "
        "`.venv/bin/python docs/make_thesis_reproduction.py > docs/thesis-reproduction.md`). "
        "Every value in the column *ours* is computed by the package at generation time; "
        "the inversions call the current `trispec.pipeline.rheology.invert_curve`, so the "
        "page is regenerated whenever the inversion changes. Inputs: the Table 5.5 curves "
        "(Eq. 5.2 on 0.05-15 % slip, 300 points), F_N = 1200 N, v_train = 22 m/s "
        "(79.2 km/h), the thesis measuring wheel (Table 5.1 row 6), the S1002/UIC60 "
        "contact of Table 2.1 at 90 kN per wheel. *Verdict*: agrees within the stated "
        "tolerance, differs, or not comparable (the thesis number belongs to a curve "
        "that is not published as numbers)."
    )
    print()
    print("| thesis item | thesis | ours | verdict | where they differ and why |")
    print("| --- | --- | --- | --- | --- |")
    for r in ROWS:
        print("| " + " | ".join(c.replace("|", "\\|").replace("\n", " ") for c in r) + " |")
    print()
    print(
        "Sources of differences: OCR (Eq. 4.4, Eq. 3.x exponents, see "
        "/work/shared/thesis-notes.md and docs/thesis-findings.md), ambiguous inputs (the "
        "H1/H2/L1-L3/Ex curves of chapter 6 are single measured curves shown only as "
        "plots; the 460 mm is a radius in 2.1.1 and a diameter in 2.1.2), caption against "
        "table (Fig. 7.6's S_0 = 1 against Table 6.4's 2.0), and the identifiability of "
        "one curve (η0 and z enter only through ln(η(p_m)/h_c))."
    )


if __name__ == "__main__":
    main()
