"""Hostile names and texts are passed on as text, never as markup or formulas (issue 16.5).

A run directory named like HTML, a night named like a spreadsheet formula, and a
``run.toml`` whose ``track`` holds a carriage return and a DDE formula: the KMZ
balloons escape them, every CSV of OUT neutralises them (OWASP) and keeps its rows.
"""

from __future__ import annotations

import csv
import io
import xml.etree.ElementTree as ET
import zipfile

import pandas as pd
import pytest
from click.testing import CliRunner

from trispec.cli import cli
from trispec.reports.csvsafe import neutralise, safe_text
from trispec.simulator import SimConfig, simulate_campaign

RUN = '<svg onload=alert(1)>\rx'
NIGHT = '=HYPERLINK("evil")'
TRACK = "=cmd|' /C calc'!A0\rline two"


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    root = tmp_path_factory.mktemp("hostile")
    cfg = SimConfig.from_options(seed=4, nights=1, runs_per_night=1, duration_s=40.0,
                                 realities="vibration_noise", video=False)
    sim = simulate_campaign(root / "sim", cfg)
    night = next(p for p in sim.campaign_dir.iterdir() if p.is_dir())
    run = next(p for p in night.iterdir() if p.is_dir())
    run = run.rename(run.with_name(RUN))
    (run / "run.toml").write_text(f'track = "{TRACK.replace(chr(13), chr(92) + "r")}"\n')
    night.rename(night.with_name(NIGHT))
    out = root / "out"
    res = CliRunner().invoke(cli, ["run", str(sim.campaign_dir), "-o", str(out), "-q",
                                   "--skip", "clips,mcap,rheology"])
    assert res.exit_code == 0, res.output
    return out


def test_csv_rows_stay_rows_and_formulas_are_text(hostile):
    text = (hostile / "classifier.csv").read_text(encoding="utf-8")
    rows = list(csv.reader(io.StringIO(text, newline="")))
    df = pd.read_csv(hostile / "classifier.csv", dtype=str)
    assert len(df) == len(rows) - 1 >= 3
    # text stays text: the run name with its CR as LF, the formula night quoted by "'"
    assert (df["run"] == RUN.replace("\r", "\n")).all(), df["run"].unique()
    assert (df["night"] == "'" + NIGHT).all(), df["night"].unique()
    for name in ("classifier.csv", "runs.csv", "class_shares.csv"):
        cells = [c for r in csv.reader(io.StringIO((hostile / name).read_text(), newline=""))
                 for c in r]
        assert not [c for c in cells if c[:1] in ("=", "+", "@") or "\r" in c], name
    assert (df["track"].str.startswith("'=cmd")).all(), df["track"].unique()
    runs = pd.read_csv(hostile / "runs.csv", dtype=str)
    assert len(runs) == 1


def test_kmz_balloons_hold_no_markup_from_names(hostile):
    with zipfile.ZipFile(hostile / "campaign.kmz") as z:
        doc = ET.fromstring(z.read("doc.kml"))
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    texts = [d.text or "" for d in doc.iterfind(".//k:description", ns)]
    assert texts
    # the balloon HTML (after XML unescaping) carries the names as escaped text
    assert any("&lt;svg onload=alert(1)&gt;" in t or "%3Csvg" in t for t in texts)
    for t in texts:
        assert "<svg" not in t, t[:200]


def test_safe_text_rules():
    assert safe_text("=1+1") == "'=1+1"
    assert safe_text("-1") == "-1" and safe_text("-0.5e3") == "-0.5e3"
    assert safe_text("@SUM(A1)") == "'@SUM(A1)"
    assert safe_text("a\rb") == "a\nb" and safe_text("a\r\nb") == "a\nb"
    assert safe_text("plain") == "plain" and safe_text(3.5) == 3.5
    df = neutralise(pd.DataFrame({"a": ["=x", "ok"], "b": [1.0, 2.0]}))
    assert list(df["a"]) == ["'=x", "ok"] and list(df["b"]) == [1.0, 2.0]
