r"""Per-cycle TSV (output contract B): ``slip_pct<TAB>cof``, traction then braking half.

The text is made by one C-level ``%`` formatting call over all rows (format
``%.5g<TAB>%.5g<LF>`` repeated), with slip rounded to 4 and COF to 5 decimals first:
the bytes pandas' ``DataFrame.to_csv(sep="\t", float_format="%.5g")`` wrote before
(pandas applies ``float_format % value`` to each float), without building a frame
(~0.3 ms instead of ~9 ms for a 1,200-row curve; ``tests/test_curve_tsv.py`` keeps the
pandas writer as the byte-identity reference).  :func:`write_curve_tsvs` writes the
curves of a run with :func:`trispec.atomic.atomic_write_many` (the folder made once),
each formatted as bytes (:func:`curve_tsv_bytes`).
"""

from __future__ import annotations

import numpy as np

from ..atomic import atomic_write_many, atomic_write_text

HEADER = "slip_pct\tcof\n"


def _rows(slip_pct, cof) -> np.ndarray:
    """(n, 2) rows of the finite samples, slip rounded to 4 and COF to 5 decimals."""
    slip_pct, cof = np.asarray(slip_pct, dtype=np.float64), np.asarray(cof, dtype=np.float64)
    ok = np.isfinite(slip_pct) & np.isfinite(cof)
    rows = np.empty((int(np.count_nonzero(ok)), 2))
    rows[:, 0] = np.round(slip_pct[ok], 4)
    rows[:, 1] = np.round(cof[ok], 5)
    return rows


def curve_tsv_text(slip_pct: np.ndarray, cof: np.ndarray) -> str:
    """TSV text: header line then one row per sample (NaN samples left out)."""
    rows = _rows(slip_pct, cof)
    return HEADER + ("%.5g\t%.5g\n" * len(rows)) % tuple(rows.ravel().tolist())


_HEADER_BYTES = HEADER.encode("ascii")


def curve_tsv_bytes(slip_pct: np.ndarray, cof: np.ndarray) -> bytes:
    """``curve_tsv_text(slip_pct, cof).encode()``, formatted as bytes.

    ``bytes % values`` formats each float with the same ``%.5g`` conversion as
    ``str % values`` (CPython's ``PyOS_double_to_string`` for both) and gives the ASCII
    bytes directly: about 10 % faster, and no encoding step.
    """
    rows = _rows(slip_pct, cof)
    return _HEADER_BYTES + (b"%.5g\t%.5g\n" * len(rows)) % tuple(rows.ravel().tolist())


def write_curve_tsv(path, slip_pct, cof) -> None:
    """Write one curve TSV atomically."""
    atomic_write_text(path, curve_tsv_text(np.asarray(slip_pct), np.asarray(cof)))


def write_curve_tsvs(items) -> None:
    """Write the TSV of each ``(path, slip_pct, cof)`` atomically, one after the other.

    The bytes of :func:`write_curve_tsv` for each; a kill between two files leaves the
    earlier ones complete and the later ones absent, none half-written.
    """
    atomic_write_many((p, curve_tsv_bytes(s, c)) for p, s, c in items)
