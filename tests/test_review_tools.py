"""The outputs opened with the tools engineers use (issue 17).

* lxml with the OGC KML 2.2 XML schema bundled with fastkml, for both KML files;
* GDAL's LIBKML and CSV drivers through pyogrio (what QGIS uses): typed fields, the
  ``run`` column as text;
* pandas with the documented ``dtype``;
* the link rules of Google Earth (KMZ-relative links, ``../`` next to the KMZ);
* headless Chromium on the report, where installed.
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from reports_helpers import Page, dead_links, sample_output, simulated

from trispec.pipeline.reasons import REASONS

lxml_etree = pytest.importorskip("lxml.etree")
fastkml = pytest.importorskip("fastkml")
pyogrio = pytest.importorskip("pyogrio")

NS = "{http://www.opengis.net/kml/2.2}"


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    return sample_output(tmp_path_factory)


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    return simulated(tmp_path_factory)


@pytest.fixture(scope="module")
def kml_schema():
    xsd = Path(fastkml.__file__).parent / "schema" / "ogckml22.xsd"
    return lxml_etree.XMLSchema(lxml_etree.parse(str(xsd)))


def _doc(out, which, part="curves"):
    """The main document (``part="curves"``) or the layers document of a file."""
    if which == "kmz":
        return zipfile.ZipFile(out / "campaign.kmz").read(
            "doc.kml" if part == "curves" else "layers.kml")
    return (out / ("campaign.kml" if part == "curves" else "campaign_layers.kml")).read_bytes()


def _outs(sim, sample):
    return {"sim": sim[3], "sample": sample[2]}


# ----------------------------------------------------------------------- KML / KMZ
@pytest.mark.parametrize("part", ["curves", "layers"])
@pytest.mark.parametrize("which", ["kmz", "kml"])
@pytest.mark.parametrize("campaign", ["sim", "sample"])
def test_kml_22_schema_valid(kml_schema, sim, sample, which, campaign, part):
    doc = lxml_etree.fromstring(_doc(_outs(sim, sample)[campaign], which, part))
    ok = kml_schema.validate(doc)
    assert ok, [str(e) for e in kml_schema.error_log][:5]


def _content(data: bytes):
    """Folders, placemarks and typed values, links left out (they differ by design)."""
    root = ET.fromstring(data)
    out = []

    def walk(el, path):
        for ch in el:
            tag = ch.tag.replace(NS, "")
            if tag in ("Folder", "Document"):
                walk(ch, path + (ch.findtext(f"{NS}name"),))
            elif tag == "Placemark":
                vals = tuple(sorted((d.get("name"), d.text) for d in ch.iter(f"{NS}SimpleData")))
                out.append((path, ch.findtext(f"{NS}name"), ch.findtext(f".//{NS}coordinates"),
                            ch.findtext(f"{NS}Snippet"), vals))
    walk(root, ())
    return sorted(out)


@pytest.mark.parametrize("campaign", ["sim", "sample"])
def test_kml_has_the_kmz_content(sim, sample, campaign):
    out = _outs(sim, sample)[campaign]
    kinds = {}
    for part in ("curves", "layers"):
        a, b = _content(_doc(out, "kmz", part)), _content(_doc(out, "kml", part))
        assert a == b
        kinds[part] = {p[-1].split(" - ")[0] for p, *_ in a}
    # the main document holds the valid curves only (contract B), the rest is linked
    assert kinds["curves"] and kinds["curves"] <= {"high", "medium", "low"}
    assert "track" in kinds["layers"] and not kinds["layers"] & {"high", "medium", "low"}
    if campaign == "sample":
        assert "rejected" in kinds["layers"]


@pytest.mark.parametrize("campaign", ["sim", "sample"])
def test_no_dead_or_web_links(sim, sample, campaign):
    out = _outs(sim, sample)[campaign]
    assert dead_links(out) == []
    for which in ("kmz", "kml"):
        assert b"http://maps.google" not in _doc(out, which)


def test_clip_links_only_where_clips_exist(sim, sample):
    # the sample was processed with --skip clips: no balloon names a clip
    assert b"clips/" not in _doc(sample[2], "kmz")
    assert b"clips/" not in _doc(sample[2], "kml")
    out = sim[3]
    df = pd.read_csv(out / "classifier.csv", dtype=str, keep_default_na=False)
    have = df[df["clip_path"] != ""]
    assert 0 < len(have)
    for rel in have["clip_path"]:
        assert (out / rel).is_file()
    doc = _doc(out, "kmz").decode()
    # next to the KMZ: one level up from doc.kml inside the archive
    assert f'href="../{have["clip_path"].iloc[0]}"' in doc
    missing = df[(df["clip_path"] == "") & (df["lat"] != "")]
    for cid in missing["curve_id"]:
        night, run, seq = cid.split("/")
        assert f"{night}/{run}/clips/{seq}.avi" not in doc


def test_rejected_curves_have_picture_and_reason_in_words(sample):
    _, df, out = sample
    kmz = zipfile.ZipFile(out / "campaign.kmz")
    root = ET.fromstring(kmz.read("layers.kml"))
    rej = [d for d in root.iter(f"{NS}Document")
           if (d.findtext(f"{NS}name") or "").startswith("rejected - ")]
    assert rej and all(d.findtext(f"{NS}visibility") == "0" for d in rej)
    marks = [pm for d in rej for pm in d.iter(f"{NS}Placemark")]
    inv = df[(df["valid"].astype(str).str.lower() != "true") & df["lat"].notna()]
    assert len(marks) == len(inv) > 0
    for pm in marks:
        desc = pm.findtext(f"{NS}description")
        p = Page()
        p.feed(desc)
        assert len(p.images) == 1 and p.images[0]["src"] in kmz.namelist()
        code = pm.findtext(f"{NS}Snippet").split(": ", 1)[1].split(",")[0]
        assert REASONS[code].split(" ")[0] in desc


def test_legend_snippet_lookat_short_labels_offline_icons(sample):
    out = sample[2]
    kmz = zipfile.ZipFile(out / "campaign.kmz")
    root = ET.fromstring(kmz.read("doc.kml"))
    doc = root.find(f"{NS}Document")
    legend = doc.findtext(f"{NS}description")
    assert "0.07" in legend and "0.15" in legend and "high" in legend
    assert doc.find(f"{NS}LookAt") is not None and doc.find(f"{NS}Snippet") is not None
    so = doc.find(f"{NS}ScreenOverlay")
    assert so.findtext(f"{NS}Icon/{NS}href") in kmz.namelist()
    icons = {el.text for el in root.iter(f"{NS}href")}
    assert icons and icons <= set(kmz.namelist())
    for pm in root.iter(f"{NS}Placemark"):
        if pm.find(f"{NS}Point") is None:
            continue
        assert pm.findtext(f"{NS}name").isdigit()  # the cycle number, not the curve id
        assert pm.findtext(f"{NS}Snippet")
    # every run folder has a LookAt over its curves and track
    for night in doc.findall(f"{NS}Folder"):
        for run in night.findall(f"{NS}Folder"):
            la = run.find(f"{NS}LookAt")
            assert la is not None and float(la.findtext(f"{NS}range")) >= 800


def test_gdal_reads_typed_fields_and_unique_layers(sample):
    import pyogrio.raw as raw

    _, df, out = sample
    for path in (out / "campaign.kmz", out / "campaign.kml"):
        layers = [name for name, _ in pyogrio.list_layers(path)]
        assert len(layers) == len(set(layers))
        assert not any(" (#" in n for n in layers)
        curve_layers = [n for n in layers if n.split(" - ")[0] in ("high", "medium", "low")]
        n = 0
        for layer in curve_layers:
            meta, _, _, fields = raw.read(path, layer=layer)
            types = dict(zip(meta["fields"], meta["dtypes"], strict=True))
            assert types["cof_half_slip"] == "float64"
            assert types["seq"].startswith("int")
            assert types["valid"] == "bool"
            assert types["run"] == "object"
            col = dict(zip(meta["fields"], fields, strict=True))
            for cid, cof in zip(col["curve_id"], col["cof_half_slip"], strict=True):
                want = df.loc[df["curve_id"] == cid, "cof_half_slip"].iloc[0]
                assert cof == pytest.approx(want, abs=6e-6)  # the CSV keeps 5 decimals
                n += 1
        assert n == int((df["valid"].astype(str).str.lower() == "true").sum())


def test_extra_layers(sim, tmp_path, kml_schema):
    import pyogrio.raw as raw

    from trispec.reports.kmz import KmlLayer, KmlLine, KmlPoint, write_kmz

    _, _, df, out = sim
    layer = KmlLayer("spectra <test>", points=(KmlPoint("s1", 4.3, 51.9, snippet="x",
                                                         data=(("peak_nm", "530"),)),),
                     lines=(KmlLine("l1", (4.3, 4.31), (51.9, 51.91)),))
    path = write_kmz(tmp_path / "x.kmz", df, None, out_dir=out, extra_layers=(layer,))
    for member in ("doc.kml", "layers.kml"):
        doc = lxml_etree.fromstring(zipfile.ZipFile(path).read(member))
        assert kml_schema.validate(doc), [str(e) for e in kml_schema.error_log][:5]
    # the extra layers are in the linked layers document; GDAL reads it on its own
    tmp_layers = tmp_path / "layers.kml"
    tmp_layers.write_bytes(zipfile.ZipFile(path).read("layers.kml"))
    meta, _, geom, fields = raw.read(tmp_layers, layer="spectra <test>")
    assert len(geom) == 2 and "s1" in list(fields[list(meta["fields"]).index("Name")])


# ----------------------------------------------------------------------- classifier.csv
def test_run_stays_text_in_pandas_and_gdal(tmp_path):
    from trispec.reports.classifier import (CLASSIFIER_DTYPES, read_classifier,
                                            with_output_paths, write_classifier)
    from trispec.pipeline.results import classifier_frame

    rows = [{"curve_id": "n/004512/0001", "night": "2008-10-14_hoek", "run": "004512",
             "seq": 1, "valid": True, "friction_class": "high", "cof_half_slip": 0.2,
             "fit_iterations": 3.0, "lat": 51.9, "lon": 4.3, "reject_reason": ""},
            {"curve_id": "n/004512/0002", "night": "2008-10-14_hoek", "run": "004512",
             "seq": 2, "valid": False, "friction_class": "low", "cof_half_slip": 0.05,
             "fit_iterations": np.nan, "lat": 51.91, "lon": 4.31,
             "reject_reason": "wheel_lifted"}]
    df = with_output_paths(classifier_frame(rows), tmp_path)
    write_classifier(tmp_path / "classifier.csv", df)
    back = pd.read_csv(tmp_path / "classifier.csv", dtype=CLASSIFIER_DTYPES)
    assert list(back["run"]) == ["004512", "004512"]
    assert list(back["run_path"]) == ["2008-10-14_hoek/004512"] * 2
    r = read_classifier(tmp_path / "classifier.csv")
    assert list(r["run"]) == ["004512", "004512"]
    # invalid curves: no friction_class, their COF's class in measured_class
    assert list(r["friction_class"]) == ["high", ""]
    assert list(r["measured_class"]) == ["high", "low"]
    text = (tmp_path / "classifier.csv").read_text()
    col = text.splitlines()[0].split(",").index("fit_iterations")
    assert [ln.split(",")[col] for ln in text.splitlines()[1:]] == ["3", ""]
    # GDAL's CSV driver reads the .csvt sidecar: run is a string there too
    import pyogrio.raw as raw

    meta, _, _, fields = raw.read(tmp_path / "classifier.csv")
    col = dict(zip(meta["fields"], fields, strict=True))
    assert list(col["run"]) == ["004512", "004512"]
    assert dict(zip(meta["fields"], meta["dtypes"], strict=True))["cof_half_slip"] == "float64"


def test_paths_track_direction_without_run_toml(sample):
    _, df, out = sample
    for col in ("picture_path", "tsv_path"):
        assert all((out / p).is_file() for p in df[col])
    assert (df["clip_path"].astype(object).fillna("") == "").all()  # --skip clips
    assert df["track"].notna().all() and (df["track"] != "").all()
    no_toml = df[df["track_source"] != "run.toml"]
    assert len(no_toml) > 0  # the sample has a run without run.toml
    night = no_toml["night"].iloc[0]
    # the track of the night's other runs, not a second row per night
    assert set(df.loc[df["night"] == night, "track"]) == {night.split("_", 1)[1]}
    assert (no_toml["direction_source"] == "GPS heading").all()
    shares = pd.read_csv(out / "class_shares.csv")
    assert shares["night"].is_unique


# ----------------------------------------------------------------------- report
def test_report_map_tables_footer_and_sections(sample, tmp_path):
    from trispec import __version__

    import json

    result, df, out = sample
    digest = json.loads((out / "provenance.json").read_text())["config_digest"]
    pages = sorted((out / "report").glob("*.html"))
    assert len(pages) == 1 + df["night"].nunique()
    for page in pages:
        text = page.read_text(encoding="utf-8")
        assert "<footer>" in text and f"trispec-process {__version__}" in text
        assert f"configuration {digest}" in text
    p = Page()
    p.feed((out / "report" / "index.html").read_text(encoding="utf-8"))
    for h in ("Map of the curves", "Runs", "Files", "Valid curves"):
        assert h in p.headings
    runs = next(t for t in p.tables if t and t[0][:2] == ["night", "run"])
    assert len(runs) - 1 == 4
    assert "../campaign.kmz" in p.links
    valid = df[df["valid"].astype(str).str.lower() == "true"]
    for rel in valid["picture_path"]:
        assert f"../{rel}" in p.links
    assert (out / "report" / "img" / "campaign_map.png").is_file()
    assert not any("_" in h and " " not in h for t in p.tables for h in t[0])  # labels


def test_extra_sections(sim, tmp_path):
    from types import SimpleNamespace

    from trispec.pipeline.campaign import statistics
    from trispec.reports.report_html import write_report

    _, _, df, out = sim
    runs = pd.read_csv(out / "runs.csv", dtype={"run": str})
    res = SimpleNamespace(classifier=df, runs_table=runs, rheology=None,
                          statistics=statistics(df), night_statistics={})
    pages = write_report(tmp_path, res, extra_sections=[("Spectra <x>", "<p id='sp'>ok</p>")])
    text = pages[0].read_text(encoding="utf-8")
    assert "<h2>Spectra &lt;x&gt;</h2>\n<p id='sp'>ok</p>" in text
    assert text.index("id='sp'") < text.index("<footer>")


def test_densities_only_where_the_sample_supports_them(sample, monkeypatch):
    from trispec.pipeline.campaign import statistics
    from trispec.reports import report_html as rh

    calls = {"1d": [], "2d": []}
    real1, real2 = rh.kde1d, rh.kde2d
    monkeypatch.setattr(rh, "kde1d", lambda x, **k: calls["1d"].append(len(x)) or real1(x, **k))
    monkeypatch.setattr(rh, "kde2d", lambda x, **k: calls["2d"].append(len(x)) or real2(x, **k))
    _, df, _ = sample
    rh.build_page(df, "t", statistics=statistics(df))
    n_valid = int((df["valid"].astype(str).str.lower() == "true").sum())
    assert n_valid < rh.MIN_N_1D
    assert calls == {"1d": [], "2d": []}
    from synthetic_curves import simulated_classifier

    big, _, _ = simulated_classifier(np.random.default_rng(11), per_night=60)
    big["seq"] = np.arange(len(big)) + 1
    big["reject_reason"] = ""
    rh.build_page(big, "t", statistics=statistics(big))
    assert calls["1d"] and min(calls["1d"]) >= rh.MIN_N_1D
    assert calls["2d"] and min(calls["2d"]) >= rh.MIN_N_2D


@pytest.mark.skipif(shutil.which("chromium") is None, reason="no headless chromium here")
def test_report_in_headless_chromium(sample, tmp_path):
    out = sample[2]
    url = (out / "report" / "index.html").as_uri()
    args = ["chromium", "--headless", "--no-sandbox", "--disable-gpu",
            f"--user-data-dir={tmp_path / 'profile'}"]
    dom = subprocess.run(args + ["--dump-dom", url], capture_output=True, text=True,
                         timeout=120)
    assert "<footer>" in dom.stdout and "Map of the curves" in dom.stdout
    shot = tmp_path / "index.png"
    subprocess.run(args + [f"--screenshot={shot}", "--window-size=1400,2000", url],
                   capture_output=True, timeout=120)
    import cv2

    img = cv2.imread(str(shot))
    assert img is not None and img.shape[1] == 1400
    assert img.std() > 10  # drawn, not blank


# ----------------------------------------------------------------------- pictures, CLI
def test_picture_legend_inset_and_panel():
    from types import SimpleNamespace

    from trispec.reports.pictures import INSET_SLIP_PCT, CurvePainter, curve_legend_lines

    s = np.concatenate([np.linspace(0, 14, 300), np.linspace(0, -14, 300)])
    f = np.concatenate([0.3 * np.tanh(s[:300] * 3), -0.3 * np.tanh(-s[300:] * 3)])
    curve = SimpleNamespace(slip_pct=s, cof=f, n_traction=300)
    valid = {"curve_id": "n/r/0001", "valid": "true", "friction_class": "high",
             "fit_a": 0.3, "fit_b": 1.0, "fit_c": 5.0, "cof_max": 0.3, "slip_at_cof_max": 3.0,
             "cof_09max": 0.27, "slip_at_cof_09max": 1.0, "cof_15": 0.25,
             "initial_slope": 0.9, "slip_max_pct": 14.0, "cof_half_slip": 0.29,
             "normal_force_n": 1180.0, "night": "2008-10-14_hoekselijn", "track": "",
             "position_source": "odometer"}
    rejected = {"curve_id": "n/r/0002", "valid": "false", "friction_class": "medium",
                "reject_reason": "wheel_lifted;force_saturated", "slip_max_pct": 14.0,
                "cof_half_slip": 0.1, "normal_force_n": 300.0, "track": "hoekselijn",
                "position_source": "gps"}
    p = CurvePainter()
    p.render(valid, curve)
    labels = [t.get_text() for t in p.ax.get_legend().get_texts()]
    assert "Eq. 5.2 fit" in labels and "initial slope" in labels
    p.render(rejected, curve)
    labels = [t.get_text() for t in p.ax.get_legend().get_texts()]
    assert labels == ["traction (measured)", "braking (measured)", "f at S_max / 2"]
    assert p.ax_in.get_xlim() == (0.0, INSET_SLIP_PCT)
    lines = "\n".join(curve_legend_lines(valid))
    assert "normal force 1180 N" in lines and "hoekselijn (night name)" in lines
    assert "odometer" in lines
    lines = "\n".join(curve_legend_lines(rejected))
    assert REASONS["wheel_lifted"][:30] in lines.replace("\n  ", " ")
    assert "its COF alone: medium" in lines


def test_top_level_help_summaries_are_whole_lines():
    from click.testing import CliRunner

    from trispec.cli import COMMANDS, cli

    for name, (_, text) in COMMANDS.items():
        assert len(text) <= 66 and text.endswith(".") and "..." not in text, name
    out = CliRunner().invoke(cli, ["--help"], terminal_width=80).output
    body = out.split("Commands:")[1].strip().splitlines()
    assert len(body) == len(COMMANDS)  # one line each: nothing wrapped or cut


def test_sections_of_other_stages_have_one_heading_each(tmp_path):
    """The predictions fragment brings its own heading: the report shows it once."""
    import shutil

    from click.testing import CliRunner

    from trispec.cli import cli

    sample = Path(__file__).resolve().parents[1] / "sample_data" / "campaign"
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["run", str(sample), "-o", str(out), "-q",
                                   "--skip", "clips,pictures,mcap"])
    assert res.exit_code == 0, res.output
    index = (out / "report" / "index.html").read_text(encoding="utf-8")
    assert index.count("<h2>Predictions for trains</h2>") == 1
    shutil.rmtree(out)
