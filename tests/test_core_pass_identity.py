"""The faster core pass gives the same results (issue 13, round 2).

Each shortcut against the plain computation it replaces, on data made to hit its
corners: the selection-network running median against ``scipy.ndimage.median_filter``
(0-1 principle for the network, ties, block edges, float32, NaN fallback); the KML
documents of both files from one build against one build per file (hostile texts);
the Botev fixed point with its tables made once; the time-base decision reusing its
residuals in the outlier pass; the decision-unit medians by ``np.partition`` against
``np.median``; the in-order shortcut of ``stamp_outliers`` against the sort.  (The KML
text builder against the ElementTree build: ``tests/test_campaign_stage_speed.py``.)
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest
from scipy.ndimage import median_filter

from trispec.pipeline import kde, sync
from trispec.reports import kmz


@pytest.mark.parametrize("size", [3, 5, 7, 9, 11])
def test_median_network_selects_the_median_of_every_01_input(size):
    net = sync._median_network(size)
    for bits in itertools.product((0, 1), repeat=size):
        w = list(bits)
        for i, j, need_min, need_max in net:
            lo, hi = min(w[i], w[j]), max(w[i], w[j])
            if need_min:
                w[i] = lo
            if need_max:
                w[j] = hi
        assert w[size // 2] == sorted(bits)[size // 2]


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_running_median_equals_median_filter(dtype):
    rng = np.random.default_rng(5)
    block = sync._NETWORK_BLOCK
    for size in (3, 7, 11):
        for n in (size, size + 1, 1000, block - 1, block, block + 1, 2 * block + 5):
            x = rng.normal(size=n).astype(dtype)
            x[::5] = np.round(x[::5])          # ties
            x[rng.integers(0, n, 3)] = 50.0    # spikes
            got = sync._running_median(x, size)
            assert got.dtype == x.dtype
            assert np.array_equal(got, median_filter(x, size=size, mode="nearest"))
    x = rng.normal(size=500)
    x[10] = np.nan   # not finite: median_filter's own handling, unchanged
    assert np.array_equal(sync._running_median(x, 7), median_filter(x, 7, mode="nearest"),
                          equal_nan=True)


def test_despike_as_before():
    rng = np.random.default_rng(9)
    x = np.cumsum(rng.normal(size=70_000)) * 0.01 + rng.normal(size=70_000) * 0.01
    x[rng.integers(0, len(x), 40)] += 5.0
    med = median_filter(x, 7, mode="nearest")
    dev = np.abs(x - med)
    # the robust scale per block of 1024 samples, the last block taking the remainder
    edges = list(range(0, len(x) // 1024 * 1024, 1024)) + [len(x)]
    lim = np.concatenate([np.full(b - a, 6.0 * 1.4826 * np.median(dev[a:b]))
                          for a, b in zip(edges[:-1], edges[1:], strict=True)])
    spike = dev > lim
    clean, n = sync.despike(x, 7, 6.0)
    assert n == spike.sum() >= 40
    assert np.array_equal(clean, np.where(spike, med, x))


def _classifier():
    rows = []
    for run, k in itertools.product(("101", "2<&>"), range(6)):
        rows.append({
            "night": "n\u00fcght", "run": run, "seq": k + 1,
            "curve_id": f"n/{run}/{k + 1:04d}",
            "friction_class": ("high", "medium", "low")[k % 3],
            "valid": k != 4, "reject_reason": "" if k != 4 else "data_gap",
            "lat": 52.0 + 0.001 * k, "lon": 4.3 + 0.001 * k,
            "start_utc": f"2008-10-14T22:0{k}:00.000000Z",
            "stop_utc": f"2008-10-14T22:0{k}:05.000000Z",
            "cof_half_slip": 0.1 + 0.03 * k, "track": "a & b <c>",
            "tsv_path": f"n/{run}/curves/{k + 1:04d}.tsv",
            "picture_path": f"n/{run}/curves/{k + 1:04d}.png" if k % 2 else "",
            "clip_path": ""})
    return pd.DataFrame(rows)


def test_kml_documents_of_one_build_equal_one_build_per_file():
    df = _classifier()
    t = np.arange(0, 40) * 500_000_000 + pd.Timestamp("2008-10-14T22:00:00Z").value
    tracks = {("n\u00fcght", "101"): {"utc_ns": t, "lat": 52 + 1e-5 * np.arange(40),
                                       "lon": 4.3 + 1e-5 * np.arange(40)}}
    packed = frozenset({"n/101/0002", "n/2<&>/0004"})
    both = kmz.build_kml_documents(df, tracks, packed, modes=("kml", "kmz"))
    for mode in ("kml", "kmz"):
        assert both[mode] == kmz.build_kml_document(df, tracks, packed, mode=mode)
    assert both["kml"] != both["kmz"]


def test_kde_fixed_point_tables_change_no_bit():
    rng = np.random.default_rng(2)
    a2 = rng.random(2 ** 10 - 1) ** 4
    isq = np.arange(1, 2 ** 10, dtype=float) ** 2
    tables = kde._fixed_point_tables(isq, a2)
    for t in (1e-6, 1e-4, 3e-3, 0.05):
        assert kde._fixed_point(t, 321, isq, a2, tables) == kde._fixed_point(t, 321, isq, a2)


def test_time_base_outlier_pass_reuses_its_residuals(monkeypatch):
    rng = np.random.default_rng(4)
    n, per = 6000, 5_000_000
    t_true = np.cumsum(rng.integers(4_000_000, 6_000_000, n)).astype(np.int64)
    t_reg = np.arange(n, dtype=np.int64) * per
    counts = np.round(np.cumsum(np.full(n, 40.0))).astype(np.int64)
    cases = [t_true, t_reg + rng.integers(0, per // 3, n)]
    cases[1][::97] += per // 2
    plain = sync._stamp_outliers
    for t in cases:
        t = np.sort(t)
        got = sync.decide_time_base(t, [counts], "x")
        with monkeypatch.context() as m:   # the outlier pass recomputing everything
            m.setattr(sync, "_stamp_outliers",
                      lambda tt, cc, p, evidence=None: plain(tt, cc, p))
            ref = sync.decide_time_base(t, [counts], "x")
        assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])
        assert repr(got[2]) == repr(ref[2])


def _group_robust_size_plain(x, group, n_groups):
    """The plain computation the partition loop replaces: np.median per group."""
    ok = np.isfinite(x)
    g, v = group[ok], np.abs(x[ok])
    count = np.bincount(g, minlength=n_groups)
    med = np.full(n_groups, np.nan)
    for j in np.flatnonzero(count):
        med[j] = 1.4826 * np.median(v[g == j])
    return med, count


def test_group_robust_size_equals_median_per_group():
    rng = np.random.default_rng(13)
    for trial in range(200):
        n = int(rng.integers(1, 2000))
        n_groups = int(rng.integers(1, 30))
        group = rng.integers(0, n_groups, n)
        if trial % 2:
            group = np.sort(group)            # decision units come in runs
        x = rng.normal(size=n) * 10.0 ** rng.uniform(-9, 3)
        if trial % 3 == 0:
            x = np.round(x, 1)                # ties, even groups of equal values
        x[rng.random(n) < 0.1] = np.nan       # no evidence there
        got = sync._group_robust_size(x, group, n_groups + 2)
        want = _group_robust_size_plain(x, group, n_groups + 2)
        assert np.array_equal(got[0], want[0], equal_nan=True)
        assert np.array_equal(got[1], want[1])


def _stamp_outliers_plain(t_ns, max_step_s):
    t = np.asarray(t_ns, np.int64)
    bad = (t < sync._UTC_MIN_NS) | (t >= sync._UTC_MAX_NS)
    idx = np.flatnonzero(~bad)
    if len(idx) < 2:
        return bad
    order = idx[np.argsort(t[idx], kind="stable")]
    group = np.concatenate([[0], np.cumsum(np.diff(t[order]) > max_step_s * 1e9)])
    bulk = int(np.argmax(np.bincount(group)))
    bad[order[group != bulk]] = True
    return bad


def test_stamp_outliers_in_order_shortcut_as_the_sort():
    rng = np.random.default_rng(4)
    t0 = 1_224_028_800 * 10**9
    for trial in range(100):
        n = int(rng.integers(2, 500))
        t = t0 + np.cumsum(rng.integers(0, 3 * 10**9, n))   # repeats and wide steps
        if trial % 4 == 1:
            t[rng.integers(0, n)] = 0                         # 1970
        if trial % 4 == 2:
            rng.shuffle(t)                                    # not in order
        if trial % 4 == 3:
            t = t0 + np.arange(n) * 10**6                     # in order, one bulk
        assert np.array_equal(sync.stamp_outliers(t, 2.0), _stamp_outliers_plain(t, 2.0))


def test_kml_with_characters_xml_cannot_hold_is_well_formed():
    # a control character in a night, run or track name (or a lone surrogate) made the
    # whole campaign.kml unreadable; now it is U+FFFD, in both builders alike
    import xml.etree.ElementTree as ET

    df = _classifier()
    df["track"] = df["track"].astype(object)
    df.loc[0, "track"] = "Hoek\x01se\x1flijn"
    df.loc[1, "track"] = "a\ud800b\ufffe"
    df.loc[2, "night"] = "n\x0bight"
    docs = kmz.build_kml_documents(df, None, frozenset(), modes=("kml", "kmz"))
    for mode, doc in docs.items():
        root = ET.fromstring(doc)            # expat refuses what XML 1.0 does not allow
        text = ET.tostring(root, encoding="unicode")
        assert "Hoek\ufffdse\ufffdlijn" in text and "\x01" not in text, mode
