"""Classification statistics of a campaign (thesis 5.4.7.1: Table 5.3, Figs. 5.24, 5.25).

All functions take the classifier table (``classifier.csv``, contract B.1) and count
only valid curves.  ``valid`` may be bool or the text ``true``/``false`` of the CSV.
The class of a curve is its ``friction_class`` column; where that column is missing
it is derived from ``cof_half_slip`` with :func:`classify_cof`.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

CLASSES = ("low", "medium", "high")
"""Friction classes of thesis Table 5.3, in ascending COF."""

LOW_LIMIT = 0.07
"""Upper COF limit of the low class (thesis Table 5.3: braking from 140 km/h)."""

HIGH_LIMIT = 0.15
"""Lower COF limit of the high class (thesis Table 5.3: the timetable value of NS)."""

COF_RANGES = {"low": f"< {LOW_LIMIT}", "medium": f"{LOW_LIMIT} .. {HIGH_LIMIT}",
              "high": f"> {HIGH_LIMIT}"}


class StatsInputError(ValueError):
    """The classifier table lacks a column the statistic needs."""


def classify_cof(cof_half_slip, low: float = LOW_LIMIT, high: float = HIGH_LIMIT) -> np.ndarray:
    """Friction class of Table 5.3 from the COF at half the maximum slip.

    ``low`` below ``low`` (0.07), ``high`` above ``high`` (0.15), ``medium`` in
    between (both limits included); NaN gives an empty string.  The one place the
    class limits are applied (``Config.classes`` may move them).
    """
    f = np.asarray(cof_half_slip, dtype=float)
    out = np.where(f < low, "low", np.where(f > high, "high", "medium"))
    return np.where(np.isfinite(f), out, "")


def _require(df: pd.DataFrame, columns: Sequence[str], what: str) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise StatsInputError(
            f"{what} needs the classifier columns {list(columns)}; missing {missing}."
        )


_TRUE_TEXT = ("true", "1", "yes")


def is_true(value) -> bool:
    """The one reading of a ``valid`` cell: True for ``True``, 1 and the text ``true``.

    Text is read case-insensitively (``true``, ``1``, ``yes``); ``false``, empty
    text, None and NaN are False.  (``bool("false")`` would be True: never use it.)
    """
    if isinstance(value, str):
        return value.strip().lower() in _TRUE_TEXT
    if value is None:
        return False
    try:
        return bool(value == 1 or value is True)
    except (TypeError, ValueError):
        return False


def valid_mask(classifier: pd.DataFrame) -> np.ndarray:
    """Boolean mask of the valid rows (:func:`is_true` of every ``valid`` cell)."""
    _require(classifier, ["valid"], "valid_mask")
    v = classifier["valid"]
    if v.dtype == bool:
        return v.to_numpy()
    return np.fromiter((is_true(x) for x in v), dtype=bool, count=len(v))


def _valid_with_class(classifier: pd.DataFrame) -> pd.DataFrame:
    df = classifier.loc[valid_mask(classifier)].copy()
    if "friction_class" not in df.columns:
        _require(df, ["cof_half_slip"], "The friction class")
        df["friction_class"] = classify_cof(df["cof_half_slip"])
    df["friction_class"] = df["friction_class"].astype(str).str.strip().str.lower()
    bad = sorted(set(df["friction_class"]) - set(CLASSES))
    if bad:
        raise StatsInputError(
            f"Invalid friction_class values {bad} in valid rows. Allowed values are "
            f"{list(CLASSES)}."
        )
    return df


def class_table(classifier: pd.DataFrame) -> pd.DataFrame:
    """Table 5.3: number and percentage of valid curves per friction class.

    Returns
    -------
    pandas.DataFrame
        Rows ``low``, ``medium``, ``high``; columns ``friction_class``,
        ``cof_range`` (text), ``count``, ``percentage`` [%] (of the valid curves;
        NaN when there are none).
    """
    df = _valid_with_class(classifier)
    counts = df["friction_class"].value_counts().reindex(list(CLASSES), fill_value=0)
    total = int(counts.sum())
    pct = 100.0 * counts / total if total else counts * np.nan
    return pd.DataFrame({
        "friction_class": list(CLASSES),
        "cof_range": [COF_RANGES[k] for k in CLASSES],
        "count": counts.to_numpy().astype(int),
        "percentage": pct.to_numpy().astype(float),
    })


def cof_histogram(classifier: pd.DataFrame, bins: int = 50, width: float = 0.01) -> pd.DataFrame:
    """Fig. 5.24: histogram of ``cof_half_slip`` of the valid curves.

    ``bins`` classes of ``width`` from 0 (thesis: 50 classes of 0.01).  The first
    and last bins are open-ended: a value below 0 counts in the first, one at or
    above ``bins * width`` in the last, so the counts add up to the valid curves.

    Returns
    -------
    pandas.DataFrame
        Columns ``bin_low``, ``bin_high`` [-], ``friction_class`` (of the bin centre),
        ``count``, ``fraction`` [-] and ``density`` (fraction / width) [1/COF].
    """
    if bins < 1 or not width > 0:
        raise ValueError(f"Invalid histogram: bins={bins} must be >= 1 and width={width} > 0.")
    df = _valid_with_class(classifier)
    _require(df, ["cof_half_slip"], "cof_histogram")
    f = pd.to_numeric(df["cof_half_slip"], errors="coerce").to_numpy(dtype=float)
    f = f[np.isfinite(f)]
    k = np.clip(np.floor(f / width + 1e-9).astype(int), 0, bins - 1)
    counts = np.bincount(k, minlength=bins)
    edges = np.arange(bins + 1) * width
    total = counts.sum()
    frac = counts / total if total else np.full(bins, np.nan)
    return pd.DataFrame({
        "bin_low": np.round(edges[:-1], 12),
        "bin_high": np.round(edges[1:], 12),
        "friction_class": classify_cof(0.5 * (edges[:-1] + edges[1:])),
        "count": counts,
        "fraction": frac,
        "density": frac / width,
    })


def class_shares(classifier: pd.DataFrame, by: Sequence[str] = ("night",)) -> pd.DataFrame:
    """Fig. 5.25: share of each friction class per night (and track).

    Parameters
    ----------
    classifier : pandas.DataFrame
        The classifier table.
    by : sequence of str, default ("night",)
        Grouping columns.  When the table has a ``track`` column and ``by`` does
        not name it, ``track`` is added (the thesis's figure is per location).

    Returns
    -------
    pandas.DataFrame
        One row per group, sorted by the grouping columns (night names begin with
        the date), columns ``*by``, ``n_valid``, ``count_low``, ``count_medium``,
        ``count_high``, ``pct_low``, ``pct_medium``, ``pct_high`` [%].
    """
    by = list(by)
    if "track" in classifier.columns and "track" not in by:
        by.append("track")
    _require(classifier, by, "class_shares")
    df = _valid_with_class(classifier)
    if df.empty:
        cols = by + ["n_valid"] + [f"count_{k}" for k in CLASSES] + [f"pct_{k}" for k in CLASSES]
        return pd.DataFrame(columns=cols)
    keys = df[by].astype(object).where(df[by].notna(), "").astype(str)
    table = pd.crosstab([keys[c] for c in by], df["friction_class"])
    table = table.reindex(columns=list(CLASSES), fill_value=0).sort_index()
    out = table.reset_index()
    out.columns = by + [f"count_{k}" for k in CLASSES]
    n = table.sum(axis=1).to_numpy()
    out.insert(len(by), "n_valid", n)
    for k in CLASSES:
        out[f"pct_{k}"] = 100.0 * out[f"count_{k}"] / n
    return out
