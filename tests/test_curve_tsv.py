"""The curve TSV writer (output contract B) writes the bytes of the pandas writer it
replaced, kept here as the reference.
"""

from __future__ import annotations

import io

import numpy as np
import pandas as pd

from trispec.ingest.curves import read_curve_tsv
from trispec.reports.curves import curve_tsv_text, write_curve_tsv


def pandas_reference(slip_pct: np.ndarray, cof: np.ndarray) -> str:
    """The writer up to issue 13 (``pandas.DataFrame.to_csv``)."""
    ok = np.isfinite(slip_pct) & np.isfinite(cof)
    df = pd.DataFrame({"slip_pct": np.round(slip_pct[ok], 4), "cof": np.round(cof[ok], 5)})
    buf = io.StringIO()
    df.to_csv(buf, sep="\t", index=False, lineterminator="\n", float_format="%.5g")
    return buf.getvalue()


def _curves(rng):
    n = 1200
    slip = np.concatenate([np.linspace(0, 12, n // 2), np.linspace(0, -12, n // 2)])
    yield slip + rng.normal(0, 0.01, n), 0.1 + rng.normal(0, 0.02, n)
    # ties of the 5-digit rounding, negative zeros, tiny and huge values, NaN and inf
    ties = np.array([12.3455, -12.3445, 10.00005, 99999.5, 0.00005, -0.00004, 1e-5, 0.0])
    odd = np.array([np.nan, np.inf, -np.inf, 1e300, -1e-300, 123456.789, 5e-5, -0.0])
    yield np.concatenate([ties, odd, rng.normal(0, 30, 50)]), np.concatenate(
        [odd, ties, rng.normal(0, 1e6, 50)])
    yield (np.round(rng.uniform(-20, 20, 3000), 4) + rng.choice([0, 5e-5], 3000),
           np.round(rng.uniform(-2, 2, 3000), 5) + rng.choice([0, 5e-6], 3000))
    yield np.zeros(0), np.zeros(0)


def test_bytes_identical_to_the_pandas_writer():
    rng = np.random.default_rng(13)
    for slip, cof in _curves(rng):
        assert curve_tsv_text(slip, cof) == pandas_reference(slip, cof)


def test_round_trip_through_the_reader(tmp_path):
    slip = np.linspace(-10, 10, 401)
    cof = 0.1 * np.tanh(slip)
    slip[7] = np.nan
    p = tmp_path / "0001.tsv"
    write_curve_tsv(p, slip, cof)
    s, c = read_curve_tsv(p)
    ok = np.isfinite(slip)
    assert len(s) == ok.sum()
    assert np.allclose(s, slip[ok], atol=5e-4) and np.allclose(c, cof[ok], atol=5e-6)


def test_header_only_without_samples():
    assert curve_tsv_text(np.array([np.nan]), np.array([0.1])) == "slip_pct\tcof\n"
