"""Representative traction curves (trispec.pipeline.representative)."""

import numpy as np
import pandas as pd
import pytest
from synthetic_curves import SPREAD_A, TABLE_5_5, simulated_classifier

from trispec.pipeline.representative import (
    RepresentativeConfig,
    anderson_darling_normal,
    find_modes,
    lognormal_through_points,
    mode_and_spread,
    night_groups,
    night_separation,
    representative_curves,
)


@pytest.fixture(scope="module", params=[11, 12])
def campaign(request):
    rng = np.random.default_rng(request.param)
    df, truth, abc = simulated_classifier(rng)
    return df, (truth, abc), representative_curves(df)


def test_five_representative_curves_match_table_5_5_within_spread(campaign):
    df, (truth, abc), (kp, fits) = campaign
    assert fits.representative.tolist() == ["High 1", "High 2", "High 3", "Medium", "Low"]
    for _, row in fits.iterrows():
        a, b, c = TABLE_5_5[row.representative]
        if row.representative == "High 3":
            # The limit 0.15 cuts High 3 near its mode (43 % of its curves fall
            # below, into the medium class: see the module's Limits): what the
            # high class holds of it is a plateau from a = 0.167 up, and the
            # representative is compared with the mode of the generating a of
            # exactly those curves.
            held = (truth == "High 3") & (df.friction_class == "high").to_numpy()
            a = mode_and_spread(abc[0][held])[0]
        assert abs(row.a - a) <= row.a_spread, row.representative
        assert abs(row.b - b) <= row.b_spread, row.representative
        assert abs(row.c - c) <= row.c_spread, row.representative
        # Eq. 5.2 through the modal key points (the thesis's Table 5.5 route)
        assert abs(row.a_keypoints - a) <= row.a_spread
        assert abs(row.b_keypoints - b) <= 2 * row.b_spread
    # High 1 and High 2 come from the first three nights, High 3 from the rest
    first = fits.set_index("representative").nights
    assert first["High 1"] == first["High 2"]
    assert all(n.startswith("2008-09") for n in first["High 1"].split(";"))
    assert not any(n.startswith("2008-09") for n in first["High 3"].split(";"))


def test_keypoint_rows_are_table_5_4_like(campaign):
    df, _, (kp, fits) = campaign
    assert set(kp.parameter) == {"initial_slope", "cof_max", "slip_at_cof_max", "cof_09max",
                                 "slip_at_cof_09max", "cof_15", "slope_15"}
    table = kp.pivot(index="parameter", columns="representative", values="value")
    spread = kp.pivot(index="parameter", columns="representative", values="spread")
    # Table 5.4 pattern: the spread of 0.9 max is 0.9 times that of max
    np.testing.assert_allclose(spread.loc["cof_09max"], 0.9 * spread.loc["cof_max"], rtol=0.02)
    # thesis finding: the maximum COF is reached below 3 % slip in the classes with
    # b < ln 3 (all but High 3, whose b = 1.28 puts it at 3.6 %)
    for name in ("High 1", "High 2", "Medium", "Low"):
        assert table.loc["slip_at_cof_max", name] < 3.0
    # initial slope orders the classes as Table 5.4 does
    assert list(table.loc["initial_slope"].sort_values(ascending=False).index) == [
        "High 1", "High 2", "High 3", "Medium", "Low"]


def test_table_5_5_follows_from_table_5_4_points():
    # Thesis Table 5.4 (points) -> Table 5.5 (a, b, c): exact for High 2 and High 3.
    a, b, c = lognormal_through_points([2.75, 1.20, 15.0], [0.30, 0.26, 0.17])
    assert (round(a, 2), round(b, 2), round(c, 2)) == (0.30, 1.03, 4.98)
    a, b, c = lognormal_through_points([3.00, 1.50, 15.0], [0.18, 0.16, 0.13])
    assert (round(a, 2), round(b, 2), round(c, 2)) == (0.18, 1.28, 6.19)
    assert np.isnan(lognormal_through_points([1, 2, 3], [0.3, 0.1, 0.3])[0])  # convex


def test_mode_and_spread_of_a_normal_sample():
    rng = np.random.default_rng(7)
    x = rng.normal(0.37, 0.053, 3000)
    mode, spread = mode_and_spread(x)
    assert mode == pytest.approx(0.37, abs=0.01)
    assert spread == pytest.approx(0.053, rel=0.1)
    # a second, distant family does not inflate the spread of the main mode
    mode2, spread2 = mode_and_spread(np.concatenate([x, rng.normal(0.18, 0.03, 1000)]))
    assert mode2 == pytest.approx(0.37, abs=0.015) and spread2 == pytest.approx(0.053, rel=0.15)
    assert mode_and_spread([0.2, 0.4]) == (pytest.approx(0.3), pytest.approx(1.4826 * 0.1))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_find_modes_one_blob_versus_two(seed):
    rng = np.random.default_rng(seed)
    cfg = RepresentativeConfig()
    one = rng.normal([0.3, 0.0], [0.04, 0.2], (1500, 2))
    centres, labels = find_modes(one, cfg)
    assert len(centres) == 1 and np.all(labels == 0)
    two = np.r_[one, rng.normal([0.3, 1.2], [0.04, 0.2], (700, 2))]
    centres, labels = find_modes(two, cfg)
    assert len(centres) == 2
    assert np.mean(labels[:1500] == labels[0]) > 0.97
    assert np.mean(labels[1500:] != labels[0]) > 0.97


def test_night_groups_split_jumps_and_chain_drifts():
    rng = np.random.default_rng(8)
    cfg = RepresentativeConfig()
    rows = []
    for i, centre in enumerate([0.33, 0.33, 0.33, 0.18, 0.18]):        # a jump
        rows += [{"night": f"n{i}", "cof_09max": v, "initial_slope": 0.5}
                 for v in rng.normal(centre, 0.03, 100)]
    groups = night_groups(pd.DataFrame(rows), ["cof_09max", "initial_slope"], cfg)
    assert groups == [["n0", "n1", "n2"], ["n3", "n4"]]
    rows = []
    for i, centre in enumerate(np.linspace(0.18, 0.33, 8)):             # a slow drift
        rows += [{"night": f"n{i}", "cof_09max": v, "initial_slope": 0.5}
                 for v in rng.normal(centre, 0.03, 100)]
    groups = night_groups(pd.DataFrame(rows), ["cof_09max", "initial_slope"], cfg)
    assert len(groups) == 1


def test_invalid_and_failed_rows_are_ignored(campaign):
    df, _, (kp, fits) = campaign
    spoiled = df.copy()
    spoiled.loc[::2, "valid"] = False
    spoiled.loc[1::4, "fit_ok"] = False
    kp2, fits2 = representative_curves(spoiled)
    n_used = fits2.n_curves.sum()
    assert n_used <= (spoiled.valid & spoiled.fit_ok).sum()
    assert fits2.representative.tolist()[:2] == ["High 1", "High 2"]
    with pytest.raises(ValueError, match="Invalid representative-curve settings"):
        representative_curves(df, config={"nonsense": 1})


def test_anderson_darling_statistic_matches_scipy():
    from scipy import stats

    rng = np.random.default_rng(3)
    for x in (rng.normal(2.0, 0.5, 40), rng.lognormal(0.0, 0.8, 300)):
        n = x.size
        ref = stats.anderson(x, dist="norm", method="interpolate").statistic
        assert anderson_darling_normal(x) == pytest.approx(ref * (1 + 4 / n - 25 / n ** 2),
                                                           rel=1e-10)
    # the G-means critical value: a normal sample passes, two families do not
    assert anderson_darling_normal(rng.normal(0, 1, 400)) < 1.8692
    assert anderson_darling_normal(np.r_[rng.normal(0, 1, 200), rng.normal(3.5, 1, 200)]) > 1.8692
    assert anderson_darling_normal([1.0, 2.0, 3.0]) == np.inf          # too few to judge


def test_night_separation_is_d_prime_and_not_shrunk_by_a_mixture():
    rng = np.random.default_rng(5)
    x = rng.normal(0.0, 1.0, (4000, 1))
    assert night_separation(x, x + 2.0)[0] == pytest.approx(2.0, abs=0.1)
    assert night_separation(x + 2.0, x)[0] == pytest.approx(2.0, abs=0.1)     # symmetric
    assert night_separation(x, x)[0] == pytest.approx(0.0, abs=0.05)
    # a September-like night (High 1 with High 2, in cof_09max) against a later
    # one (High 3): the wide spread of the mixture does not bring them together
    sept = np.r_[rng.normal(0.33, 0.045, 70), rng.normal(0.27, 0.035, 50)]
    late = rng.normal(0.17, 0.028, 25)
    assert night_separation(sept, late)[0] > 3.0


def test_night_groups_keep_two_family_nights_apart_from_the_rest():
    """The first nights hold High 1 and High 2, the later High 3 with few curves."""
    rng = np.random.default_rng(33)
    rows = []
    for i in range(3):
        for centre, sd, n in (((0.33, -0.1), (0.045, 0.3), 72), ((0.27, -1.0), (0.035, 0.3), 48)):
            v = rng.normal(centre, sd, (n, 2))
            rows += [{"night": f"2008-09-{i + 10}", "cof_09max": p, "initial_slope": q}
                     for p, q in v]
    for i in range(4):
        v = rng.normal((0.17, -1.4), (0.025, 0.25), (25, 2))
        rows += [{"night": f"2008-10-{i + 10}", "cof_09max": p, "initial_slope": q} for p, q in v]
    groups = night_groups(pd.DataFrame(rows), ["cof_09max", "initial_slope"],
                          RepresentativeConfig())
    assert groups == [[f"2008-09-{i + 10}" for i in range(3)],
                      [f"2008-10-{i + 10}" for i in range(4)]]


def test_a_family_skewed_by_the_logarithm_stays_one_summit():
    """Low-like curves (a = 0.065 +- 28 %) with the initial slope in log scale.

    The logarithm gives the family a long lower tail, which the density can make
    a second summit of; the normality test in linear scale keeps it one family.
    Without ``log_columns`` the test only sees the skewed log scale and splits
    more often.
    """
    cfg = RepresentativeConfig()
    split_with = split_without = 0
    for seed in range(30):
        rng = np.random.default_rng(seed)
        a = rng.normal(0.065, 0.018, 400)
        a = a[a > 0.013]
        cof = 0.9 * a + rng.normal(0, 0.003, a.size)
        slope = 1.6 * a * np.exp(rng.normal(0, 0.1, a.size))
        pts = np.c_[cof, np.log(slope)]
        split_with += len(find_modes(pts, cfg, (False, True))[0]) > 1
        split_without += len(find_modes(pts, cfg)[0]) > 1
    assert split_with <= 1
    assert split_without >= 4


def test_five_representative_curves_over_many_campaigns():
    """The five families of Table 5.5 on twenty synthetic campaigns.

    Each campaign puts about 40 % of High 3 below the limit 0.15 into the medium
    class and the tails of Medium into its neighbours; none of that may make a
    sixth representative curve, nor merge two of the five.  The spreads recover
    the per-curve spread of ``a`` the families were drawn with (the ± of Table
    5.4); campaign to campaign they scatter by some 15 %.  High 3 is cut near its
    mode by the class limit (module docstring, Limits), so its mode of ``a`` may
    fall beyond its spread from 0.18 in a few campaigns.
    """
    names, ratios, hits = [], [], {k: [] for k in TABLE_5_5}
    for seed in range(101, 121):
        df, truth, _ = simulated_classifier(np.random.default_rng(seed), per_night=200)
        _, fits = representative_curves(df)
        names.append(tuple(fits.representative))
        for _, row in fits.iterrows():
            a, b, c = TABLE_5_5[row.representative]
            hits[row.representative].append(
                abs(row.a - a) <= row.a_spread and abs(row.b - b) <= row.b_spread
                and abs(row.c - c) <= row.c_spread)
            if row.representative != "High 3":
                ratios.append(row.a_spread / SPREAD_A[row.representative])
    assert all(n == ("High 1", "High 2", "High 3", "Medium", "Low") for n in names), names
    for name in ("High 1", "High 2", "Medium", "Low"):
        assert np.mean(hits[name]) >= 0.95, (name, hits[name])
    assert np.mean(hits["High 3"]) >= 0.8, hits["High 3"]
    ratios = np.array(ratios)
    assert 0.9 <= np.median(ratios) <= 1.1
    assert np.mean(np.abs(ratios - 1) <= 0.3) >= 0.9, ratios
