"""The pipeline end to end through the CLI, against the simulator's ground truth.

Acceptance figures of issue 2: >= 98 % of valid cycles found and valid, no invalid
cycle marked valid, |cof_half_slip error| <= 0.01 for 95 % of curves, class right for
>= 97 % of the curves away from the class limits, start position within 5 m (median).
"""

from __future__ import annotations

import hashlib
import os
import stat

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from conftest import make_campaign
from trispec.cli import cli
from trispec.reports.classifier import REQUIRED_COLUMNS, read_classifier
from truth_compare import match, metrics


def test_full_campaign_meets_acceptance_figures(full_campaign, full_output):
    out, res = full_output
    assert res.exit_code == 0, res.output
    m = match(out / "classifier.csv", full_campaign.truth_dir)
    fig = metrics(m)
    assert fig["n_expected_valid"] > 100
    assert fig["found_valid_fraction"] >= 0.98, fig
    assert fig["false_valid"] == 0, fig
    assert fig["cof_err_p95"] <= 0.01, fig
    assert fig["class_ok_fraction"] >= 0.97, fig
    assert fig["position_err_median_m"] <= 5.0, fig


def test_reasons_agree_with_truth(full_campaign, full_output):
    out, _ = full_output
    m = match(out / "classifier.csv", full_campaign.truth_dir)
    inv = m[~m["expected_valid"] & m["matched"]]
    # every detected invalid truth cycle carries the truth's reason among its own
    for reason in ("wheel_lifted", "force_saturated", "data_gap"):
        sel = inv[inv["expected_reason"] == reason]
        assert len(sel) > 0, reason
        has = sel["reject_reason_det"].str.split(";").apply(lambda r, code=reason: code in r)
        assert has.mean() >= 0.9, (reason, sel[["reject_reason_det"]])


def test_classifier_contract(full_output):
    out, _ = full_output
    text = (out / "classifier.csv").read_text(encoding="utf-8")
    header = text.splitlines()[0].split(",")
    assert set(REQUIRED_COLUMNS) <= set(header)
    df = read_classifier(out / "classifier.csv")
    assert df["curve_id"].is_unique
    assert (df["curve_id"] == df["night"] + "/" + df["run"] + "/"
            + df["seq"].map("{:04d}".format)).all()
    assert set(df["valid"].unique()) <= {True, False}
    assert (df.loc[df["valid"], "reject_reason"] == "").all()
    assert (df.loc[~df["valid"], "reject_reason"] != "").all()
    v = df[df["valid"]]
    assert set(v["friction_class"]) <= {"low", "medium", "high"}
    lim = np.where(v["cof_half_slip"] < 0.07, "low",
                   np.where(v["cof_half_slip"] > 0.15, "high", "medium"))
    assert (lim == v["friction_class"]).all()
    assert ((v["lat"] > 50.7) & (v["lat"] < 53.6) & (v["lon"] > 3.3) & (v["lon"] < 7.3)).all()
    assert (v["duration_s"].between(5.0, 7.0)).all()
    assert (v["train_speed_kmh"] > 20).all()
    # ISO 8601 UTC
    assert v["start_utc"].str.match(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{6}Z$").all()


def test_curve_tsv_contract(full_output):
    out, _ = full_output
    df = read_classifier(out / "classifier.csv")
    row = df[df["valid"]].iloc[0]
    path = out / row["night"] / row["run"] / "curves" / f"{int(row['seq']):04d}.tsv"
    lines = path.read_text().splitlines()
    assert lines[0] == "slip_pct\tcof"
    data = np.loadtxt(lines[1:], delimiter="\t")
    # traction half first (positive slip), then braking (negative)
    pos = data[:, 0] > 0.5
    neg = data[:, 0] < -0.5
    assert pos.sum() >= 200 and neg.sum() >= 200
    assert np.flatnonzero(pos).mean() < np.flatnonzero(neg).mean()
    assert data[:, 0].max() == pytest.approx(row["slip_max_pct"], abs=0.2)
    # COF positive on the traction side, negative on the braking side
    assert np.median(data[pos, 1]) > 0 > np.median(data[neg, 1])
    # every detected cycle has its TSV
    n_tsv = sum(1 for _ in out.glob("*/*/curves/*.tsv"))
    assert n_tsv == len(df)


def test_kml_has_one_placemark_per_valid_curve(full_output):
    import xml.etree.ElementTree as ET

    out, _ = full_output
    df = read_classifier(out / "classifier.csv")
    ns = "{http://www.opengis.net/kml/2.2}"
    root = ET.parse(out / "campaign.kml").getroot()
    valid = df[df["valid"] & df["lat"].notna()].set_index("curve_id")
    marks = {}
    for d in root.iter(f"{ns}Document"):  # the class containers "<class> - <night>/<run>"
        if (d.findtext(f"{ns}name") or "").split(" - ")[0] not in ("high", "medium", "low"):
            continue
        for pm in d.iter(f"{ns}Placemark"):
            data = {s.get("name"): s.text for s in pm.iter(f"{ns}SimpleData")}
            marks[data["curve_id"]] = pm
    assert sorted(marks) == sorted(valid.index)
    for name, pm in marks.items():
        lon, lat, *_ = map(float, pm.find(f".//{ns}coordinates").text.strip().split(","))
        assert lat == pytest.approx(valid.loc[name, "lat"], abs=1e-6)
        assert lon == pytest.approx(valid.loc[name, "lon"], abs=1e-6)
        assert pm.find(f".//{ns}when").text == valid.loc[name, "start_utc"]


def _tree_digest(root):
    """Digest of a tree; the manifest (the one file with wall-clock times) left out."""
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.name == "manifest.json":
            continue
        h.update(str(p.relative_to(root)).encode())
        if p.is_file():
            h.update(p.read_bytes())
    return h.hexdigest()


def test_read_only_campaign_is_untouched_and_outputs_are_deterministic(tmp_path):
    sim = make_campaign(tmp_path / "sim", seed=5, nights=1, runs_per_night=2, duration_s=45.0,
                        realities="all", video=False)
    camp = sim.campaign_dir
    before = _tree_digest(camp)
    modes = {}
    for p in [camp, *camp.rglob("*")]:
        modes[p] = p.stat().st_mode
        p.chmod(p.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    try:
        r1 = CliRunner().invoke(cli, ["run", str(camp), "-o", str(tmp_path / "o1"), "-q"])
        r2 = CliRunner().invoke(cli, ["run", str(camp), "-o", str(tmp_path / "o2"), "-q",
                                      "--workers", "2"])
    finally:
        for p, mode in modes.items():
            p.chmod(mode)
    assert r1.exit_code == 0, r1.output
    assert r2.exit_code == 0, r2.output
    assert _tree_digest(camp) == before
    assert _tree_digest(tmp_path / "o1") == _tree_digest(tmp_path / "o2")
    # no temporary files left behind
    assert not list((tmp_path / "o1").rglob("*.tmp"))


def test_output_inside_campaign_is_refused(tmp_path):
    sim = make_campaign(tmp_path / "sim", seed=6, nights=1, runs_per_night=1, duration_s=20.0,
                        realities="none", video=False)
    res = CliRunner().invoke(cli, ["run", str(sim.campaign_dir), "-o",
                                   str(sim.campaign_dir / "out")])
    assert res.exit_code == 2
    assert "inside the campaign" in res.output
    assert not (sim.campaign_dir / "out").exists()


def test_clean_campaign_cycles_match_truth_exactly(tmp_path):
    sim = make_campaign(tmp_path / "sim", seed=8, nights=1, runs_per_night=1, duration_s=60.0,
                        realities="none", video=False)
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["run", str(sim.campaign_dir), "-o", str(out), "-q"])
    assert res.exit_code == 0, res.output
    m = match(out / "classifier.csv", sim.truth_dir)
    det = read_classifier(out / "classifier.csv")
    truth = pd.read_csv(sim.truth_dir / "cycles.csv")
    assert len(det) == (truth["wheel_down"] != "none").sum()
    ok = m[m["expected_valid"]]
    assert ok["matched"].all() and ok["valid_det"].astype(bool).all()
    start_err = (pd.to_datetime(ok["start_utc_det"]) - pd.to_datetime(ok["start_utc"]))
    assert start_err.abs().max() < pd.Timedelta(milliseconds=2)
    assert (ok["cof_half_slip_det"] - ok["cof_half_slip"]).abs().max() < 0.004
    assert (ok["slip_max_pct_det"] - ok["slip_max_pct"]).abs().max() < 0.3
    assert (ok["train_speed_kmh_det"] - ok["train_speed_kmh"]).abs().max() < 0.2
    assert (ok["distance_m_det"] - ok["distance_m"]).abs().max() < 0.5
    for cam in (1, 2, 3):
        for end in ("start", "stop"):
            col = f"frame{cam}_{end}"
            assert (ok[col + "_det"].astype(float) == ok[col].astype(float)).all(), col


def test_runs_csv_reports_every_run(full_output):
    out, _ = full_output
    runs = pd.read_csv(out / "runs.csv", dtype=str).fillna("")
    assert len(runs) == 6
    assert (runs["status"] == "ok").all()
    # the garbage and truncated lines of part C are accounted for, with line numbers
    assert runs["log_issues"].str.contains(r"first at line \d+").any()


def test_environment_has_no_stray_files(full_output):
    out, _ = full_output
    assert (out / "provenance.json").is_file()
    assert not [p for p in out.rglob("*") if p.name.startswith(".") and p.is_file()]
    assert os.access(out / "classifier.csv", os.R_OK)
