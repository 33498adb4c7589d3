r"""Per-cycle TSV (output contract B): ``slip_pct<TAB>cof``, traction then braking half.

The text is made by one C-level ``%`` formatting call over all rows (format
``%.5g<TAB>%.5g<LF>`` repeated), with slip rounded to 4 and COF to 5 decimals first:
the bytes pandas' ``DataFrame.to_csv(sep="\t", float_format="%.5g")`` wrote before
(pandas applies ``float_format % value`` to each float), without building a frame
(~0.3 ms instead of ~9 ms for a 1,200-row curve; ``tests/test_curve_tsv.py`` keeps the
pandas writer as the byte-identity reference).
"""

from __future__ import annotations

import numpy as np

from ..atomic import atomic_write_text

HEADER = "slip_pct\tcof\n"


def curve_tsv_text(slip_pct: np.ndarray, cof: np.ndarray) -> str:
    """TSV text: header line then one row per sample (NaN samples left out)."""
    slip_pct, cof = np.asarray(slip_pct, dtype=np.float64), np.asarray(cof, dtype=np.float64)
    ok = np.isfinite(slip_pct) & np.isfinite(cof)
    rows = np.empty((int(np.count_nonzero(ok)), 2))
    rows[:, 0] = np.round(slip_pct[ok], 4)
    rows[:, 1] = np.round(cof[ok], 5)
    return HEADER + ("%.5g\t%.5g\n" * len(rows)) % tuple(rows.ravel().tolist())


def write_curve_tsv(path, slip_pct, cof) -> None:
    """Write one curve TSV atomically."""
    atomic_write_text(path, curve_tsv_text(np.asarray(slip_pct), np.asarray(cof)))
