"""Predictions for trains (thesis 5.4.2.1, 7.2.2, 7.3.2) against closed forms and the thesis.

model/wheel.py, pipeline/predictions.py and reports/predictions.py.
"""

import io
import math

import numpy as np
import pandas as pd
import pytest

from trispec.model.empirical import lognormal_traction
from trispec.model.layer import LayerRheology, layer_cof, measuring_contact
from trispec.model.wheel import (
    TABLE_2_2,
    braking_gain,
    layers_cof,
    lognormal_key_points,
    s1002_uic60_contact,
    s1002_uic60_hertz,
    traction_key_points,
)
from trispec.pipeline.predictions import (
    PREDICTION_COLUMNS,
    detection_threshold,
    predictions_table,
    rheology_from_row,
)
from trispec.reports.predictions import (
    DETECTION_STYLES,
    predictions_html,
    predictions_kml_folder,
    write_predictions_csv,
)

# Thesis Table 5.5 (Eq. 5.2 fits of the representative curves) and Table 5.4's
# maximum COF and COF at 15 %.
TABLE_5_5 = pd.DataFrame(
    dict(
        representative=["High 1", "High 2", "High 3", "Medium", "Low"],
        friction_class=["high", "high", "high", "medium", "low"],
        a=[0.37, 0.30, 0.18, 0.11, 0.065],
        b=[0.98, 1.03, 1.28, 1.05, 0.83],
        c=[7.58, 4.98, 6.19, 5.94, 5.16],
    )
)
TABLE_5_4_COF_15 = [0.25, 0.17, 0.13, 0.07, 0.033]


# --------------------------------------------------------------------------- wheel


@pytest.mark.parametrize("dy", [3, 2, 1, 0, -1, -2, -3, -4])
def test_full_size_hertz_reproduces_table_2_2(dy):
    # Table 2.1 radii, R_x = 460 mm, 90 kN, steel: a, b within 2 %, p0 within 1.3 %
    # (the thesis used the Reussner approximations; thesis-notes.md)
    a, b, p0 = TABLE_2_2[dy]
    c = s1002_uic60_hertz(dy)
    assert float(c.semi_axis_x) == pytest.approx(a, rel=0.02)
    assert float(c.semi_axis_y) == pytest.approx(b, rel=0.02)
    assert float(c.max_pressure) == pytest.approx(p0, rel=0.013)


def test_full_size_contact_is_the_hertz_contact_and_scales_with_load():
    c = s1002_uic60_contact(0, 90e3)
    h = s1002_uic60_hertz(0, 90e3)
    assert c.mean_pressure == pytest.approx(float(h.max_pressure) / 1.5, rel=1e-12)
    # Hertz: p_m ~ F^(1/3)
    c2 = s1002_uic60_contact(0, 8 * 90e3)
    assert c2.mean_pressure == pytest.approx(2 * c.mean_pressure, rel=1e-9)
    with pytest.raises(ValueError, match="Table 2.1"):
        s1002_uic60_contact(7)


def test_layers_cof_batches_layer_cof():
    names = ["table_6_2_h2", "table_6_3_l2", "table_6_4_ex", "table_6_4_ref"]
    rs = [LayerRheology.from_parameter_set(n) for n in names]
    rs.append(rs[-1].replace(heating=False))
    sp = np.geomspace(0.1, 20, 40)
    v = np.array([60.0, 70.0, 80.0, 90.0, 100.0])
    fs = s1002_uic60_contact()
    loads = [900.0, 1000.0, 1100.0, 1200.0, 1300.0]
    mcs = [measuring_contact(None, f) for f in loads]
    one = layers_cof(rs, sp, v, fs)
    many = layers_cof(rs, sp, v, mcs)
    for k, r in enumerate(rs):
        np.testing.assert_allclose(one[k], layer_cof(r, sp, v[k], fs), rtol=1e-12)
        np.testing.assert_allclose(many[k], layer_cof(r, sp, v[k], mcs[k]), rtol=1e-12)


def test_key_points_of_eq_5_2_closed_form_and_sampled():
    k = lognormal_key_points(TABLE_5_5.a, TABLE_5_5.b, TABLE_5_5.c)
    np.testing.assert_allclose(k["f_max"], TABLE_5_5.a)
    np.testing.assert_allclose(k["slip_at_f_max_pct"], np.exp(TABLE_5_5.b))
    # Table 5.4's COF at 15 % to the table's precision
    np.testing.assert_allclose(k["f_at_15_pct"], TABLE_5_4_COF_15, atol=0.0051)
    # the sampled curves give the same key points (parabola in ln S is exact for Eq. 5.2)
    sp = np.geomspace(0.05, 20, 160)
    f = lognormal_traction(sp, *(TABLE_5_5[x].to_numpy()[:, None] for x in "abc"))
    s = traction_key_points(sp, f)
    for q in k:
        np.testing.assert_allclose(s[q], k[q], rtol=2e-4)


def test_braking_gain_of_table_5_5_against_the_closed_form():
    # f(5)/f(15) = exp(((ln 15 - b)^2 - (ln 5 - b)^2) / c) for Eq. 5.2
    b, c = TABLE_5_5.b.to_numpy(), TABLE_5_5.c.to_numpy()
    closed = np.exp(((math.log(15) - b) ** 2 - (math.log(5) - b) ** 2) / c) - 1
    k = lognormal_key_points(TABLE_5_5.a, b, c)
    np.testing.assert_allclose(braking_gain(k["f_at_5_pct"], k["f_at_15_pct"]), closed)
    # Thesis 7.3.2.1 claims 30-40 %: High 1 and High 3 lie there, the others above
    inside = (closed > 0.30) & (closed < 0.41)
    assert list(inside) == [True, False, True, False, False]
    assert closed.min() > 0.30
    assert braking_gain(0.0, 0.0) != braking_gain(0.0, 0.0)  # NaN where f_old = 0


# --------------------------------------------------------------------------- detection


def test_detection_threshold_on_a_constructed_sample():
    low = np.array([0.020, 0.030, 0.040, 0.090])
    not_low = np.array([0.050, 0.080, 0.100, 0.200, 0.300, 0.035])
    f = np.concatenate([low, not_low])
    is_low = np.r_[np.ones(low.size, bool), np.zeros(not_low.size, bool)]
    d = detection_threshold(f, is_low)
    # brute force over every threshold between data points
    best = None
    for t in np.unique(np.r_[f - 1e-9, f + 1e-9]):
        miss = np.mean(~(low < t))
        fa = np.mean(not_low < t)
        if best is None or 0.5 * (miss + fa) < best[0] - 1e-15:
            best = (0.5 * (miss + fa), t)
    assert d["balanced_error"] == pytest.approx(best[0])
    # the confusion table at the threshold adds up and matches the rates
    assert d["true_low"] + d["missed_low"] == low.size
    assert d["false_low"] + d["true_not_low"] == not_low.size
    assert d["true_low"] == np.sum(low < d["threshold"])
    assert d["false_low"] == np.sum(not_low < d["threshold"])
    assert d["miss_rate"] == pytest.approx(d["missed_low"] / low.size)
    assert d["false_alarm_rate"] == pytest.approx(d["false_low"] / not_low.size)
    assert (d["true_low"], d["false_low"]) == (3, 1)  # 0.035 < t <= 0.040 < 0.05
    # AUC: share of (low, not-low) pairs with the low one smaller
    pairs = np.mean(low[:, None] < not_low[None, :])
    assert d["auc"] == pytest.approx(pairs)
    empty = detection_threshold([0.1, 0.2], [False, False])
    assert math.isnan(empty["threshold"]) and empty["true_not_low"] == 2


# --------------------------------------------------------------------------- the table


def _classifier(n=30, seed=3):
    rng = np.random.default_rng(seed)
    cls = np.array(["low", "medium", "high"])[np.arange(n) % 3]
    a = np.select([cls == "low", cls == "medium"], [0.06, 0.11], 0.30) * rng.uniform(0.8, 1.2, n)
    b = rng.uniform(0.7, 1.3, n)
    c = rng.uniform(4.5, 7.5, n)
    night = np.where(np.arange(n) < n // 2, "2008-10-01", "2008-10-02")
    df = pd.DataFrame(
        dict(
            curve_id=[f"{night[i]}/run1/{i + 1:04d}" for i in range(n)],
            night=night,
            run="run1",
            seq=np.arange(n) + 1,
            valid=np.arange(n) != n - 1,  # the last one invalid
            friction_class=cls,
            fit_a=a,
            fit_b=b,
            fit_c=c,
            lat=52.0 + 0.001 * np.arange(n),
            lon=5.0 + 0.001 * np.arange(n),
        )
    )
    df.loc[5, "fit_a"] = np.nan  # a valid curve without a fit
    return df


def _rheology_rows():
    return pd.DataFrame(
        [
            dict(
                kind="representative",
                curve_id="representative/Low",
                friction_class="low",
                speed_kmh=79.2,
                normal_load_n=1200.0,
                model="maxwell",
                eyring_stress_pa=18.5e6,
                viscosity_pa_s=0.6,
                pressure_viscosity_index=0.465,
                temperature_viscosity_index=2.0,
                temperature_viscosity_index_status="fitted",
                shear_modulus_pa=45e6,
                inlet_temperature_c=10.0,
            ),
            dict(
                kind="curve",
                curve_id="2008-10-01/run1/0001",
                friction_class="low",
                speed_kmh=79.2,
                normal_load_n=1200.0,
                model="eyring",
                eyring_stress_pa=15.7e6,
                viscosity_pa_s=0.6,
                pressure_viscosity_index=0.47,
                temperature_viscosity_index=1.5,
                inlet_temperature_c=10.0,
            ),
            dict(
                kind="curve",
                curve_id="2008-10-02/run1/0016",
                friction_class="low",
                speed_kmh=79.2,
                normal_load_n=1250.0,
                model="bl",
                f_c=0.05,
                s_ep_pct=0.5,
            ),
            dict(
                kind="curve",
                curve_id="2008-10-02/run1/0019",
                friction_class="low",
                speed_kmh=79.2,
                normal_load_n=1250.0,
                model="none",
            ),
        ]
    )


def test_rheology_from_row_round_trips_the_table_6_4_layer():
    r = rheology_from_row(_rheology_rows().iloc[0])
    ref = LayerRheology.from_parameter_set("table_6_4_ref")
    assert r == ref
    bl = rheology_from_row(_rheology_rows().iloc[2])
    assert bl.model == "bl" and bl.elastic_plastic_slip == pytest.approx(0.005)
    assert rheology_from_row(_rheology_rows().iloc[3]) is None
    assert rheology_from_row({"model": "eyring", "eyring_stress_pa": -1}) is None


@pytest.fixture(scope="module")
def table():
    return predictions_table(_classifier(), _rheology_rows(), TABLE_5_5)


def test_predictions_table_curve_section(table):
    assert list(table.columns) == list(PREDICTION_COLUMNS)
    clf = _classifier()
    cur = table[(table.section == "curve") & (table.scope == "curve")]
    measured = cur[cur.source == "measured_fit"]
    # valid curves with a finite fit only: 30 - 1 invalid - 1 without a fit
    assert measured["id"].nunique() == 28
    row = clf.iloc[7]
    g = measured[measured.id == row.curve_id].set_index("quantity")["value"]
    f5 = lognormal_traction(5.0, row.fit_a, row.fit_b, row.fit_c)
    f15 = lognormal_traction(15.0, row.fit_a, row.fit_b, row.fit_c)
    assert g["gain_5_vs_15"] == pytest.approx(f5 / f15 - 1)
    assert g["gain_opt_vs_15"] == pytest.approx(row.fit_a / f15 - 1)
    # the rheology rows: forward model on both wheels; model "none" left out
    fs = table[(table.section == "curve") & (table.source == "full_size")]
    assert set(fs["id"]) == {"representative/Low", "2008-10-01/run1/0001", "2008-10-02/run1/0016"}
    ref = LayerRheology.from_parameter_set("table_6_4_ref")
    sp = np.geomspace(0.05, 20, 4000)
    f = layer_cof(ref, sp, 79.2, s1002_uic60_contact())
    g = fs[fs.id == "representative/Low"].set_index("quantity")["value"]
    assert g["f_max"] == pytest.approx(f.max(), rel=2e-3)
    assert g["slip_at_f_max_pct"] == pytest.approx(sp[f.argmax()], rel=0.03)
    assert g["f_at_15_pct"] == pytest.approx(np.interp(15, sp, f), rel=1e-3)
    # on the measuring wheel the Table 6.4 layer gives about the Low curve's f_max
    mw = table[
        (table.id == "representative/Low")
        & (table.source == "measuring_wheel")
        & (table.quantity == "f_max")
    ]
    assert float(mw["value"].iloc[0]) == pytest.approx(0.065, rel=0.12)
    # a BL layer does not depend on the contact
    bl = table[(table.id == "2008-10-02/run1/0016") & (table.section == "curve")]
    v = bl.pivot_table(index="quantity", columns="source", values="value")
    np.testing.assert_allclose(v["full_size"], v["measuring_wheel"])


def test_predictions_table_braking_aggregates(table):
    cur = table[
        (table.section == "curve")
        & (table.scope == "curve")
        & (table.source == "measured_fit")
        & (table.quantity == "gain_5_vs_15")
    ]
    agg = table[
        (table.section == "braking")
        & (table.source == "measured_fit")
        & (table.quantity == "gain_5_vs_15")
    ].set_index("id")
    for cls in ("low", "medium", "high"):
        x = cur[cur.friction_class == cls]["value"].to_numpy()
        assert agg.loc[cls, "value"] == pytest.approx(np.median(x))
        assert agg.loc[cls, "q25"] == pytest.approx(np.percentile(x, 25))
        assert agg.loc[cls, "n"] == x.size
    night = cur[cur.night == "2008-10-02"]["value"].to_numpy()
    assert agg.loc["2008-10-02", "value"] == pytest.approx(np.median(night))
    assert agg.loc["all", "n"] == 28


def test_predictions_table_detection_matches_detection_threshold(table):
    clf = _classifier()
    ok = clf.valid & clf.fit_a.notna()
    f1 = lognormal_traction(1.0, clf.fit_a, clf.fit_b, clf.fit_c)[ok]
    want = detection_threshold(f1, (clf.friction_class == "low")[ok])
    d = table[(table.section == "detection") & (table.scope == "campaign")]
    got = d.set_index("quantity")["value"]
    for q in ("threshold", "true_low", "false_low", "missed_low", "auc"):
        assert got[q] == pytest.approx(want[q])


def test_temperature_of_table_6_4_ref(table):
    # Fig. 7.6 (F_N 1200 N, 22 m/s, G' 45 MPa): with Table 6.4's S_0 = 2 the model gives
    # +21.9 % / -20.4 % (the thesis text +25 / -21 %; docs/thesis-reproduction.md)
    t = table[(table.section == "temperature") & (table.id == "representative/Low")]
    q = t.set_index("quantity")["value"]
    assert q["s0"] == 2.0
    assert q["change_at_5c"] == pytest.approx(0.219, abs=0.002)
    assert q["change_at_15c"] == pytest.approx(-0.204, abs=0.002)
    assert "S_0 = 2 (fitted)" in t["note"].iloc[0]
    # the caption's S_0 = 1: about +10 % / -9.4 %
    rows = _rheology_rows().iloc[:1].assign(temperature_viscosity_index=1.0)
    t1 = predictions_table(_classifier().iloc[:0], rows)
    q1 = t1[t1.section == "temperature"].set_index("quantity")["value"]
    assert q1["change_at_5c"] == pytest.approx(0.100, abs=0.002)
    assert q1["change_at_15c"] == pytest.approx(-0.094, abs=0.002)
    # the Eyring row is there too; the BL row has no temperature dependence
    assert set(table[table.section == "temperature"]["id"]) == {
        "representative/Low",
        "2008-10-01/run1/0001",
    }


def test_predictions_of_the_thesis_representative_curves(table):
    rep = table[(table.scope == "representative") & (table.source == "measured_fit")]
    g = rep.pivot_table(index="id", columns="quantity", values="value")
    assert g.loc["representative/High 1", "f_max"] == 0.37
    b, c = 0.83, 5.16  # Low
    assert g.loc["representative/Low", "gain_5_vs_15"] == pytest.approx(
        math.exp(((math.log(15) - b) ** 2 - (math.log(5) - b) ** 2) / c) - 1
    )


# --------------------------------------------------------------------------- writers


def test_write_predictions_csv_round_trip(tmp_path, table):
    p = write_predictions_csv(tmp_path / "predictions.csv", table)
    back = pd.read_csv(p, keep_default_na=False, na_values=[""])
    assert list(back.columns) == list(PREDICTION_COLUMNS) and len(back) == len(table)
    np.testing.assert_allclose(back["value"], table["value"], rtol=1e-5)
    assert not [x for x in tmp_path.iterdir() if x.name != "predictions.csv"]


def test_predictions_html_escapes_and_reports_each_part(table):
    hostile = table.copy()
    hostile.loc[hostile.section == "temperature", "id"] = "<script>x</script>"
    h = predictions_html(hostile)
    assert "<script>" not in h and "&lt;script&gt;" in h
    for part in ("7.3.2.1", "7.3.2.2", "7.2.2", "5.4.2.1", "balanced error", "S_0"):
        assert part in h
    assert h.startswith('<section id="predictions">') and h.endswith("</section>")
    assert "No predictions" in predictions_html(table.iloc[:0])


def test_predictions_kml_folder(table):
    clf = _classifier()
    marks = predictions_kml_folder(table, clf)
    assert len(marks) == 28
    thr = float(
        table[(table.section == "detection") & (table.quantity == "threshold")]["value"].iloc[0]
    )
    for name, lon, lat, _desc, style in marks:
        row = clf[clf.curve_id == name].iloc[0]
        assert (lon, lat) == (row.lon, row.lat) and style in DETECTION_STYLES
        f1 = lognormal_traction(1.0, row.fit_a, row.fit_b, row.fit_c)
        called = f1 < thr
        assert style.startswith("true") == (called == (row.friction_class == "low"))
    inverted = [m for m in marks if m[0] == "2008-10-01/run1/0001"][0]
    assert "full-size wheel" in inverted[3]
    assert io.StringIO(inverted[3]).read().count("\n") == 3


def test_predictions_kml_layer_goes_into_the_kmz(table):
    import xml.etree.ElementTree as ET

    from trispec.reports.kmz import build_kml_document
    from trispec.reports.predictions import predictions_kml_layer

    clf = _classifier()
    layer = predictions_kml_layer(table, clf)
    assert len(layer.points) == 28 and not layer.visible
    assert {p.colour for p in layer.points} <= set(DETECTION_STYLES.values())
    main = ET.fromstring(build_kml_document(clf.iloc[:0], extra_layers=(layer,)))
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    # the main document links the layers document, which holds the layer
    assert main.findall(".//k:NetworkLink/k:Link/k:href", ns)[0].text == "layers.kml"
    assert not main.findall(".//k:Placemark", ns)
    doc = build_kml_document(clf.iloc[:0], extra_layers=(layer,), part="layers")
    root = ET.fromstring(doc)
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    names = [f.findtext("k:name", namespaces=ns) for f in root.iter(f"{{{ns['k']}}}Folder")]
    assert layer.name in names
    assert len(root.findall(".//k:Placemark", ns)) >= 28


def test_no_low_curves_says_the_detector_cannot_be_calibrated():
    """A campaign without low curves has no detection threshold: the report and the
    KMZ layer say so instead of printing blanks and 'nan'."""
    df = _classifier()
    df = df[df["friction_class"] != "low"].reset_index(drop=True)
    t = predictions_table(df)
    html_text = predictions_html(t)
    assert "cannot be calibrated" in html_text and "below <b>nan" not in html_text
    from trispec.reports.predictions import predictions_kml_layer

    layer = predictions_kml_layer(t, df)
    assert "cannot be calibrated" in layer.description and "nan" not in layer.description
