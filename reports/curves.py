"""Per-cycle TSV (output contract B): ``slip_pct<TAB>cof``, traction then braking half."""

from __future__ import annotations

import io

import numpy as np
import pandas as pd

from ..atomic import atomic_write_text


def curve_tsv_text(slip_pct: np.ndarray, cof: np.ndarray) -> str:
    """TSV text: header line then one row per sample (NaN samples left out)."""
    ok = np.isfinite(slip_pct) & np.isfinite(cof)
    df = pd.DataFrame({"slip_pct": np.round(slip_pct[ok], 4), "cof": np.round(cof[ok], 5)})
    buf = io.StringIO()
    df.to_csv(buf, sep="\t", index=False, lineterminator="\n", float_format="%.5g")
    return buf.getvalue()


def write_curve_tsv(path, slip_pct, cof) -> None:
    """Write one curve TSV atomically."""
    atomic_write_text(path, curve_tsv_text(np.asarray(slip_pct), np.asarray(cof)))
