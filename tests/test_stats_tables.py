"""CSV statistics tables (trispec.reports.statistics_tables)."""

import numpy as np
import pandas as pd
from synthetic_curves import simulated_classifier

from trispec.pipeline.campaign import statistics
from trispec.reports.statistics_tables import STATISTICS_FILES, write_statistics_tables


def test_writes_the_five_tables_atomically(tmp_path):
    rng = np.random.default_rng(21)
    df, truth, _ = simulated_classifier(rng, per_night=150)
    # as read back from classifier.csv: valid and fit_ok as text
    df = df.assign(valid=np.where(df.valid, "true", "false"),
                   fit_ok=np.where(df.fit_ok, "True", "False"))
    paths = write_statistics_tables(tmp_path / "out", statistics(df))
    assert [p.name for p in paths] == list(STATISTICS_FILES)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(STATISTICS_FILES)
    table = pd.read_csv(paths[0])
    assert table["count"].sum() == len(df)
    hist = pd.read_csv(paths[1])
    assert len(hist) == 50 and hist["count"].sum() == len(df)
    shares = pd.read_csv(paths[2])
    assert len(shares) == df.night.nunique()
    kp = pd.read_csv(paths[3])
    fits = pd.read_csv(paths[4])
    assert set(kp.representative) == set(fits.representative)
    assert {"a", "b", "c", "a_spread", "b_spread", "c_spread"} <= set(fits.columns)
    assert fits.representative.iloc[0].startswith("High")
    raw = paths[4].read_bytes()
    assert b"\r\n" not in raw and raw.decode("utf-8").startswith("representative,")


def test_empty_campaign_writes_headers(tmp_path):
    df = pd.DataFrame({"curve_id": ["n/r/0001"], "night": ["n"], "run": ["r"],
                       "valid": [False], "cof_half_slip": [np.nan], "friction_class": [""],
                       "cof_max": [np.nan], "slip_at_cof_max": [np.nan], "cof_09max": [np.nan],
                       "slip_at_cof_09max": [np.nan], "cof_15": [np.nan], "slope_15": [np.nan],
                       "initial_slope": [np.nan], "fit_a": [np.nan], "fit_b": [np.nan],
                       "fit_c": [np.nan]})
    paths = write_statistics_tables(tmp_path, statistics(df))
    assert pd.read_csv(paths[0])["count"].sum() == 0
    assert pd.read_csv(paths[4]).empty
