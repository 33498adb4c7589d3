"""Compare a pipeline output (classifier.csv) with the simulator's ground truth.

Detected cycles are matched to truth cycles of the same night and run by their start
time (nearest, within 0.5 s: a cycle lasts 6 s, so no two truth cycles are closer).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from trispec.reports.classifier import read_classifier


def load_truth(truth_dir) -> pd.DataFrame:
    """truth/cycles.csv with typed columns."""
    t = pd.read_csv(f"{truth_dir}/cycles.csv", dtype={"night": str, "run": str,
                                                       "expected_reason": str})
    t["expected_reason"] = t["expected_reason"].fillna("")
    for col in ("complete", "expected_valid"):
        t[col] = t[col].astype(str).str.lower() == "true"
    t["start_ns"] = utc_ns(t["start_utc"])
    return t


def utc_ns(series) -> np.ndarray:
    """ISO UTC strings to int64 nanoseconds (independent of pandas' unit choice)."""
    return pd.to_datetime(series, utc=True).dt.tz_localize(None).to_numpy().astype(
        "datetime64[ns]").astype(np.int64)


def match(classifier_csv, truth_dir, tolerance_s: float = 0.5) -> pd.DataFrame:
    """Truth rows joined with the matched detected row (columns suffixed ``_det``).

    Every truth cycle appears once; ``matched`` says whether a detection was found.
    """
    det = read_classifier(classifier_csv)
    det["start_ns"] = utc_ns(det["start_utc"])
    truth = load_truth(truth_dir)
    out = []
    for (night, run), t in truth.groupby(["night", "run"], sort=False):
        d = det[(det["night"] == night) & (det["run"] == run)]
        t = t.copy()
        if len(d):
            ds = d["start_ns"].to_numpy()
            order = np.argsort(ds)
            ds = ds[order]
            j = np.clip(np.searchsorted(ds, t["start_ns"].to_numpy()), 1, len(ds) - 1) \
                if len(ds) > 1 else np.zeros(len(t), int)
            cand = np.stack([j - 1, j]) if len(ds) > 1 else np.stack([j, j])
            dist = np.abs(ds[cand] - t["start_ns"].to_numpy()[None, :])
            best = cand[np.argmin(dist, axis=0), np.arange(len(t))]
            ok = dist.min(axis=0) <= tolerance_s * 1e9
            drow = d.iloc[order[best]].reset_index(drop=True)
            drow.columns = [c + "_det" for c in drow.columns]
            t = pd.concat([t.reset_index(drop=True), drow], axis=1)
            t["matched"] = ok
        else:
            t["matched"] = False
        out.append(t)
    return pd.concat(out, ignore_index=True)


def metrics(m: pd.DataFrame) -> dict:
    """The acceptance figures of issue 2 from a :func:`match` table."""
    exp_valid = m["expected_valid"]
    det_valid = m["matched"] & m.get("valid_det", False).fillna(False).astype(bool)
    found_valid = (exp_valid & det_valid).sum() / max(exp_valid.sum(), 1)
    false_valid = int((~exp_valid & det_valid).sum())
    both = exp_valid & det_valid
    err = (m.loc[both, "cof_half_slip_det"] - m.loc[both, "cof_half_slip"]).abs()
    away = both & ((m["cof_half_slip"] - 0.07).abs() > 0.01) & (
        (m["cof_half_slip"] - 0.15).abs() > 0.01)
    cls_ok = (m.loc[away, "friction_class_det"] == m.loc[away, "friction_class"]).mean()
    from pyproj import Geod

    g = Geod(ellps="WGS84")
    has = both & m["lat_det"].notna()
    _, _, dist = g.inv(m.loc[has, "lon"].to_numpy(), m.loc[has, "lat"].to_numpy(),
                       m.loc[has, "lon_det"].to_numpy(), m.loc[has, "lat_det"].to_numpy())
    serr = (m.loc[both, "slip_max_pct_det"] - m.loc[both, "slip_max_pct"]).abs()
    # the reason given must be the reason that applies: the truth gives the one that
    # applies first in the pipeline's own precedence (trispec.pipeline.cycles.REASON_ORDER)
    rej = m["matched"] & ~exp_valid & ~det_valid
    given = m.loc[rej, "reject_reason_det"].fillna("").astype(str).str.split(";").str[0]
    wrong = rej.copy()
    wrong.loc[rej] = given.to_numpy() != m.loc[rej, "expected_reason"].to_numpy()
    return {
        "n_truth": len(m), "n_expected_valid": int(exp_valid.sum()),
        "slip_err_p95": float(np.percentile(serr, 95)) if len(serr) else np.nan,
        "wrong_reason": int(wrong.sum()),
        "wrong_reason_rows": [f"{r.night}/{r.run}/{r.cycle_index}: {r.expected_reason} "
                              f"given as {r.reject_reason_det}"
                              for r in m[wrong].itertuples()],
        "found_valid_fraction": float(found_valid), "false_valid": false_valid,
        "cof_err_p95": float(np.percentile(err, 95)) if len(err) else np.nan,
        "class_ok_fraction": float(cls_ok) if away.any() else np.nan,
        "position_err_median_m": float(np.median(dist)) if len(dist) else np.nan,
        "position_err_p95_m": float(np.percentile(dist, 95)) if len(dist) else np.nan,
    }
