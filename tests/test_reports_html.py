"""The statistics report read with html.parser and checked against classifier.csv."""

from __future__ import annotations

import base64

import cv2
import numpy as np
import pandas as pd
import pytest
from reports_helpers import Page, sample_output, simulated

from trispec.reports.report_html import write_report


def _parse(path):
    p = Page()
    p.feed(path.read_text(encoding="utf-8"))
    return p


def _table_after(page, first_header):
    return next(t for t in page.tables if t and t[0] and t[0][0] == first_header)


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    return sample_output(tmp_path_factory)


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    return simulated(tmp_path_factory)


def test_index_sections_and_images(sample):
    _, df, out = sample
    page = _parse(out / "report" / "index.html")
    for h in ("Friction classes (Fig. 5.24, Table 5.3)", "Classes per night (Fig. 5.25)",
              "Key points (Figs. 5.27-5.32)", "Representative curves (Fig. 5.49, Tables 5.4, 5.5)",
              "Rejected curves"):
        assert h in page.headings
    assert len(page.images) >= 4
    for img in page.images:
        assert img["src"].startswith("data:image/png;base64,")
        png = base64.b64decode(img["src"].split(",", 1)[1])
        assert cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR) is not None
    # the embedded plots are also files
    files = {p.read_bytes() for p in (out / "report" / "img").glob("campaign_*.png")}
    assert {base64.b64decode(i["src"].split(",", 1)[1]) for i in page.images} <= files


def test_class_table_and_rejections_match_csv(sample):
    _, df, out = sample
    page = _parse(out / "report" / "index.html")
    valid = df[df["valid"].astype(str).str.lower() == "true"]
    t53 = _table_after(page, "class")
    counts = {row[0]: int(row[2]) for row in t53[1:]}
    assert counts == {c: int((valid["friction_class"] == c).sum())
                      for c in ("low", "medium", "high")}
    rej = _table_after(page, "reason")
    got = {row[0]: int(row[1]) for row in rej[1:]}
    codes = df.loc[df["valid"].astype(str).str.lower() != "true", "reject_reason"]
    want = pd.Series([c for s in codes for c in str(s).split(";") if c]).value_counts()
    assert got == want.to_dict() and sum(got.values()) >= len(codes) > 0
    # every rejected curve is listed with a link to its picture
    inv = df[df["valid"].astype(str).str.lower() != "true"]
    assert (inv["picture_path"].fillna("") != "").all()
    for row in inv.itertuples():
        link = f"../{row.night}/{row.run}/curves/{row.seq:04d}.png"
        assert link in page.links
        assert (out / "report" / link).resolve().is_file()


def test_night_pages(sample):
    _, df, out = sample
    index = _parse(out / "report" / "index.html")
    for night in sorted(set(df["night"])):
        href = f"night_{night}.html"
        assert href in index.links
        page = _parse(out / "report" / href)
        assert f"Night {night}" in page.headings
        sub = df[(df["night"] == night) & (df["valid"].astype(str).str.lower() == "true")]
        t53 = _table_after(page, "class")
        assert sum(int(r[2]) for r in t53[1:]) == len(sub)


def test_rheology_table_and_determinism(sim, tmp_path):
    _, _, df, out = sim
    rheo = pd.DataFrame({"curve_id": df["curve_id"].head(3), "night": df["night"].head(3),
                         "eyring_stress_pa": [1.1e6, 2.2e6, 3.3e6]})
    runs = pd.read_csv(out / "runs.csv", dtype={"run": str})
    result = _result(df, runs, rheo)
    pages = write_report(tmp_path, result)
    page = _parse(pages[0])
    assert "Rheology (inverted layer parameters)" in page.headings
    t = _table_after(page, "curve")
    assert [r[0] for r in t[1:]] == list(df["curve_id"].head(3))
    assert t[0][1] == "eyring stress [Pa]"  # the key parameter, with its unit
    assert t[2][1] == "2.2e+06"
    pages2 = write_report(tmp_path, result)
    assert [p.read_bytes() for p in pages] == [p.read_bytes() for p in pages2]
    # without a rheology table, no such section
    pages3 = write_report(tmp_path / "none", _result(df, runs, None))
    assert "Rheology (inverted layer parameters)" not in _parse(pages3[0]).headings


def _result(df, runs, rheology):
    """What the report is given: the reduced campaign (trispec.pipeline.campaign)."""
    from types import SimpleNamespace

    from trispec.pipeline.campaign import statistics

    nights = {n: statistics(df[df["night"] == n]) for n in sorted(set(df["night"]))}
    return SimpleNamespace(classifier=df, runs_table=runs, rheology=rheology,
                           statistics=statistics(df), night_statistics=nights)


def test_representative_curves_of_a_thesis_like_campaign():
    """Show the representative curves of six synthetic nights (Table 5.5 families).

    The page's table equals trispec.pipeline.representative's, with Fig. 5.49.
    """
    from synthetic_curves import simulated_classifier

    from trispec.pipeline.representative import representative_curves
    from trispec.reports.report_html import build_page

    df, _, _ = simulated_classifier(np.random.default_rng(11), per_night=120)
    df["seq"] = np.arange(len(df)) + 1
    df["reject_reason"] = ""
    from trispec.pipeline.campaign import statistics

    html_text, pngs = build_page(df, "synthetic", statistics=statistics(df))
    page = Page()
    page.feed(html_text)
    _, fits = representative_curves(df)
    assert len(fits) >= 3
    table = _table_after(page, "representative")
    assert [r[0] for r in table[1:]] == list(fits["representative"])
    col = table[0].index("a [-]")
    for r, want in zip(table[1:], fits["a"], strict=True):
        assert float(r[col]) == pytest.approx(want, rel=1e-3)
    assert "representative" in pngs and "keypoints_2d_classes" in pngs
    assert any(i["alt"] == "Fig. 5.49" for i in page.images)
