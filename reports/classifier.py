"""``classifier.csv`` (output contract B.1): one row per detected cycle."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..atomic import atomic_open
from ..pipeline.results import REQUIRED_COLUMNS, classifier_frame  # noqa: F401 (re-export)
from ..pipeline.stats import valid_mask
from .csvsafe import neutralise

#: Decimals written per column (the rest as they come).
_DECIMALS = {
    "duration_s": 3, "lat": 7, "lon": 7, "distance_m": 2, "train_speed_kmh": 2,
    "train_speed_min_kmh": 2, "rd_x_m": 2, "rd_y_m": 2, "odometer_m": 2,
    "slip_max_pct": 3, "slip_min_pct": 3, "cof_half_slip": 5, "normal_force_n": 1,
    "fx_zero_n": 2, "fit_a": 5, "fit_b": 5, "fit_c": 5, "cof_max": 5, "slip_at_cof_max": 4,
    "cof_09max": 5, "slip_at_cof_09max": 4, "cof_15": 5, "slope_15": 6, "initial_slope": 5,
    "fit_a_se": 6, "fit_b_se": 6, "fit_c_se": 6, "fit_r2": 5, "fit_rms": 6,
}


def write_classifier(path, df: pd.DataFrame) -> None:
    """Write the table as comma-separated UTF-8 with a header, atomically.

    ``valid`` is written ``true``/``false``; empty cells are empty; text cells are
    neutralised against formula injection (:mod:`trispec.reports.csvsafe`).
    """
    out = neutralise(df)
    for col, dec in _DECIMALS.items():
        if col in out.columns:
            out[col] = pd.to_numeric(out[col], errors="coerce").round(dec)
    out["valid"] = np.where(valid_mask(out), "true", "false")
    with atomic_open(path, "w") as fh:
        out.to_csv(fh, index=False, lineterminator="\n")


def read_classifier(path) -> pd.DataFrame:
    """Read a classifier.csv back (``valid`` as bool)."""
    df = pd.read_csv(path, dtype={"night": str, "run": str, "curve_id": str,
                                  "reject_reason": str, "friction_class": str})
    df["valid"] = valid_mask(df)
    df["reject_reason"] = df["reject_reason"].fillna("")
    df["friction_class"] = df["friction_class"].fillna("")
    return df
