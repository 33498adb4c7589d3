"""Benchmark: the rheology stage in bulk, and the coverage of its intervals.

Run: ``python benchmarks/bench_rheology.py [n_curves] [n_baseline] [n_coverage]``
(default 300, 10, 200).

Curves: traction halves with the simulator's field noise filtered as the pipeline does
(``tests/test_rheology_choice.field_noise_curves``) at 80 km/h and 1.2 kN: four in
five Eyring layers (Table 6.3 range: tau_0 8-16 MPa, z 0.43-0.48, S_0 1-2.5), one in
ten a Maxwell-Eyring layer (Table 6.4 Ref-like, G' 30-60 MPa), one in ten a BL layer
(Table 6.2 range).

1. Baseline, same run: one evaluation of the forward model (``ehl_cof``, Maxwell-Eyring
   with the App. H quadrature, at the 60 bins of every curve), i.e. what a single
   trial of all curves costs; and the same with the Eyring model.
2. The stage: ``rheology_table`` (what ``process.py`` runs: the representative Low
   curve of Table 5.5, every curve under ``auto``, the joint class fit) on a
   classifier of those curves; curves/s and the ratio to step 1.
3. The old path, per curve (``invert_curve(..., model="auto")``, scipy per curve) on
   the first ``n_baseline`` curves, and its agreement with the stage.
4. Coverage: 95 % intervals against the truth on ``n_coverage`` Eyring and
   ``n_coverage / 2`` Maxwell-Eyring curves (each fitted with its own model).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_rheology_choice import _coverage, field_noise_curves  # noqa: E402

from trispec.model.layer import bl_cof, ehl_cof, measuring_contact  # noqa: E402
from trispec.model.parameters import TRISPEC_WHEEL  # noqa: E402
from trispec.pipeline.rheology import (  # noqa: E402
    invert_curve,
    invert_many,
    prepare_curve,
    rheology_table,
)

FN = TRISPEC_WHEEL.normal_load  # 1.2 kN
V = 80.0
WHEEL = measuring_contact(TRISPEC_WHEEL, FN)
EY = ("eyring_stress_pa", "pressure_viscosity_index", "temperature_viscosity_index")
MX = (*EY, "shear_modulus_pa")


def eyring_truths(rng, n):
    return np.column_stack([rng.uniform(8e6, 16e6, n), rng.uniform(0.43, 0.48, n),
                            rng.uniform(1.0, 2.5, n)])


def maxwell_truths(rng, n):
    return np.column_stack([rng.uniform(15e6, 22e6, n), rng.uniform(0.44, 0.48, n),
                            rng.uniform(1.6, 2.4, n), rng.uniform(30e6, 60e6, n)])


def ey_curves(p, rng):
    return field_noise_curves(
        lambda s: ehl_cof(s[None, :], V, WHEEL, p[:, :1], 0.6, p[:, 1:2], p[:, 2:3], 10.0),
        len(p), rng)


def mx_curves(p, rng):
    return field_noise_curves(
        lambda s: ehl_cof(s[None, :], V, WHEEL, p[:, :1], 0.6, p[:, 1:2], p[:, 2:3], 10.0,
                          p[:, 3:4]),
        len(p), rng)


def make_curves(n, rng):
    n_mx = max(1, n // 10)
    n_bl = max(1, n // 10)
    n_ey = n - n_mx - n_bl
    sp, f_ey = ey_curves(eyring_truths(rng, n_ey), rng)
    _, f_mx = mx_curves(maxwell_truths(rng, n_mx), rng)
    fc, sep = rng.uniform(0.2, 0.4, (n_bl, 1)), rng.uniform(0.002, 0.005, (n_bl, 1))
    _, f_bl = field_noise_curves(lambda s: bl_cof(s[None, :], fc, sep), n_bl, rng)
    f = np.concatenate([f_ey, f_mx, f_bl])
    return sp, f, np.array(["eyring"] * n_ey + ["maxwell"] * n_mx + ["bl"] * n_bl)


def main(n_curves=300, n_baseline=10, n_coverage=200):
    import pandas as pd

    rng = np.random.default_rng(2008)
    t0 = time.perf_counter()
    sp, f, kind = make_curves(n_curves, rng)
    print(f"{n_curves} field-noise curves ({(kind == 'eyring').sum()} Eyring, "
          f"{(kind == 'maxwell').sum()} Maxwell-Eyring, {(kind == 'bl').sum()} BL) "
          f"made in {time.perf_counter() - t0:.1f} s")

    # 1. baseline: one forward evaluation of every curve at its bins
    bins = np.array([prepare_curve(sp, fi).slip_pct[:40] for fi in f])
    tau = np.full((n_curves, 1), 18e6)
    ehl_cof(bins[:2], V, WHEEL, tau[:2], 0.6, 0.46, 2.0, 10.0, 45e6)  # warm-up
    t0 = time.perf_counter()
    ehl_cof(bins, V, WHEEL, tau, 0.6, 0.46, 2.0, 10.0, 45e6)
    t_fwd_mx = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(10):
        ehl_cof(bins, V, WHEEL, tau, 0.6, 0.46, 2.0, 10.0)
    t_fwd_ey = (time.perf_counter() - t0) / 10

    # 2. the stage
    ids = [f"night/run/{i + 1:04d}" for i in range(n_curves)]
    classifier = pd.DataFrame({"curve_id": ids, "valid": True, "friction_class": "low",
                               "train_speed_kmh": V, "normal_force_n": FN})
    store = dict(zip(ids, [(sp, fi) for fi in f], strict=True))
    reps = pd.DataFrame([{"representative": "Low", "friction_class": "low",
                          "a": 0.065, "b": 0.83, "c": 5.16}])
    t0 = time.perf_counter()
    table = rheology_table(classifier, store.get, None, representative_fits=reps)
    t_stage = time.perf_counter() - t0
    cps = n_curves / t_stage

    # 3. the old per-curve path
    nb = min(n_baseline, n_curves)
    pick = np.r_[np.arange(nb // 2), np.nonzero(kind == "maxwell")[0][: nb - nb // 2]]
    t0 = time.perf_counter()
    one = [invert_curve(sp, f[i], model="auto", speed_kmh=V, normal_load=FN) for i in pick]
    t_one = time.perf_counter() - t0
    cps_1 = len(pick) / t_one

    print(f"  forward model, all {n_curves} curves x 40 bins, once : Maxwell-Eyring "
          f"{t_fwd_mx * 1e3:7.1f} ms, Eyring {t_fwd_ey * 1e3:6.1f} ms")
    print(f"  rheology stage (rheology_table, auto)   : {t_stage:7.2f} s  {cps:7.1f} curves/s"
          f"  = {t_stage / t_fwd_mx:6.0f} Maxwell-Eyring / {t_stage / t_fwd_ey:7.0f} Eyring "
          "forward evaluations")
    print(f"  old per-curve path (invert_curve, auto) : {t_one:7.2f} s  {cps_1:7.1f} curves/s "
          f"({len(pick)} curves, half Maxwell-Eyring layers); stage {cps / cps_1:.0f}x faster")
    print(f"  one recorded hour (157 inversions, issue 13) at this rate: {157 / cps:5.1f} s")
    rows = table[table["kind"] == "curve"].set_index("curve_id")
    same = dev = 0
    worst = 0.0
    for i, r in zip(pick, one, strict=True):
        row = rows.loc[ids[i]]
        same += row["model"] == r.model
        for p in MX + ("f_c", "s_ep_pct"):
            if p in r.values and r.status.get(p) == "fitted" and row[f"{p}_se"] > 0:
                worst = max(worst, abs(r.values[p] - row[p]) / row[f"{p}_se"])
                dev += 1
    print(f"  same model on {same}/{len(pick)} common curves; largest |difference| "
          f"{worst:.2f} standard errors over {dev} identified parameters")
    models = rows["model"].to_numpy()
    for k in ("eyring", "maxwell", "bl"):
        m = kind == k
        chosen = {c: int(np.sum(models[m] == c)) for c in ("bl", "eyring", "maxwell", "none")}
        print(f"  {k:8s} layers -> chosen: " + ", ".join(f"{c} {v}" for c, v in chosen.items()))
    rep = table[table["kind"] == "representative"].iloc[0]
    print(f"  Low representative curve: {rep['model']}, tau_0 {rep['eyring_stress_pa'] / 1e6:.1f}"
          f" MPa, z {rep['pressure_viscosity_index']:.3f}, S_0 "
          f"{rep['temperature_viscosity_index']:.2f}, G' {rep['shear_modulus_pa'] / 1e6:.1f} MPa "
          "(Table 6.4 Ref: 18.5, 0.465, 2.0, 45)")

    # 4. coverage
    n_mx = max(1, n_coverage // 2)
    pe, pm = eyring_truths(rng, n_coverage), maxwell_truths(rng, n_mx)
    spe, fe = ey_curves(pe, rng)
    spm, fm = mx_curves(pm, rng)
    t0 = time.perf_counter()
    re = invert_many([(spe, x) for x in fe], speed_kmh=V, normal_load=FN, model="eyring")
    rm = invert_many([(spm, x) for x in fm], speed_kmh=V, normal_load=FN, model="maxwell")
    t_cov = time.perf_counter() - t0
    for name, res, truth, names in (("Eyring", re, pe, EY), ("Maxwell-Eyring", rm, pm, MX)):
        inside, total = _coverage(res, [tuple(t) for t in truth], names)
        per = []
        for j, nm in enumerate(names):
            a, b = _coverage(res, [(t,) for t in truth[:, j]], (nm,))
            ident = sum(r.status.get(nm) == "fitted" for r in res)
            per.append(f"{nm} {100 * a / max(b, 1):.0f} % (identified on {ident}/{len(res)})")
        print(f"  coverage of 95 % intervals, {len(res)} {name} curves: {inside}/{total} = "
              f"{100 * inside / max(total, 1):.1f} %; " + "; ".join(per))
    print(f"  ({n_coverage + n_mx} coverage fits in {t_cov:.1f} s)")


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:4]]
    main(*args)
