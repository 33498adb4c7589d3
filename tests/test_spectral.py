"""Friction from the spectral cameras (issue 15): features, grouped evaluation, model I/O,
simulator scenes and the ``spectra`` CLI end to end.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from trispec.cli import cli
from trispec.ingest.spectral import read_frame_log
from trispec.pipeline import spectral as sp
from trispec.simulator import NightSpec, Realities, SimConfig, simulate_campaign
from trispec.simulator import spectra as ss
from trispec.simulator.video import CAM_SIZE, render_gray16

LABEL = {"High 1": "high", "High 2": "high", "High 3": "high", "Medium": "medium",
         "Low": "low"}
COF = {"high": 0.2, "medium": 0.11, "low": 0.05}


# ------------------------------------------------------------------ synthetic frames
def known_frames(n=20, h=120, w=200, bands=6, seed=0):
    """Frames with a known rail and background spectrum, dark rows, code rows, dead
    pixels, a drifting rail head and a changing exposure.
    """
    rng = np.random.default_rng(seed)
    rows = h - 24
    rail_spec = np.repeat(np.linspace(0.3, 0.9, bands), rows // bands)  # per scene row
    bg_spec = np.full(rows, 0.1)
    centre = (w / 2 + 30 * np.sin(np.arange(n) / 3.0)).astype(int)
    gain = np.linspace(0.6, 1.4, n)
    imgs = np.empty((n, h, w), np.uint16)
    for i in range(n):
        img = np.zeros((h, w))
        img[:16] = np.where((np.arange(w) // 10 + i) % 2, 65535, 0)
        img[16:24] = 500
        col = np.zeros(w)
        col[centre[i] - 20:centre[i] + 20] = 1
        img[24:] = 500 + 40000 * gain[i] * (rail_spec[:, None] * col + bg_spec[:, None]
                                            * (1 - col))
        img[16:] += rng.normal(0, 5, (h - 16, w))
        imgs[i] = np.clip(np.rint(img), 0, 65535)
    dead = (rng.integers(24, h, 15), rng.integers(0, w, 15))
    imgs[:, dead[0], dead[1]] = 0
    expected = np.log(np.linspace(0.3, 0.9, bands) / 0.1)
    return imgs, expected, centre


def test_frame_features_recover_known_spectra():
    imgs, expected, centre = known_frames()
    lay = sp.frame_layout(imgs[:16], n_bands=6)
    assert abs(lay.dark - 500) < 3  # from the dark rows, not assumed
    assert len(lay.scene_rows) == 96  # 16 code rows and 8 dark rows left out
    assert lay.good.sum() == lay.good.size - 15 or lay.good.sum() >= lay.good.size - 15
    r = sp.frame_features(imgs, lay)
    assert np.isfinite(r["features"]).all()
    np.testing.assert_allclose(r["features"], np.broadcast_to(expected, r["features"].shape),
                               atol=0.01)
    # the rail head is found where it drifted to (run of 40 px centred on centre - 0.5)
    np.testing.assert_allclose(r["centre_px"], centre - 0.5, atol=1.0)
    np.testing.assert_allclose(r["width_px"], 40, atol=2)


def test_frame_features_cancel_exposure_and_lamp_colour():
    imgs, expected, _ = known_frames(n=4)
    lay = sp.frame_layout(imgs, n_bands=6)
    f0 = sp.frame_features(imgs, lay)["features"]
    tint = np.linspace(0.5, 1.5, imgs.shape[1])[None, :, None]  # lamp colour per row
    dark = 500
    tinted = np.where(np.arange(imgs.shape[1])[None, :, None] >= 24,
                      dark + (imgs.astype(float) - dark) * tint * 0.7, imgs)
    tinted = np.clip(np.rint(tinted), 0, 65535).astype(np.uint16)
    f1 = sp.frame_features(tinted, lay)["features"]
    np.testing.assert_allclose(f1, f0, atol=0.01)


def test_frame_without_rail_head_has_no_features():
    imgs, _, _ = known_frames(n=3)
    flat = imgs.copy()
    flat[:, 24:, :] = 8000
    lay = sp.frame_layout(imgs, n_bands=6)
    r = sp.frame_features(flat, lay)
    assert np.isnan(r["features"]).all() and np.isnan(r["centre_px"]).all()


def test_layout_without_dark_rows_notes_it():
    imgs, _, _ = known_frames(n=3)
    lay = sp.frame_layout(imgs[:, 24:, :], n_bands=6)
    assert lay.dark == 0.0 and any("no dark rows" in n for n in lay.notes)


# ------------------------------------------------------------------ scene campaigns
def scene_curves(scene: str, n_nights=4, per_night=24, frames=3, seed=0) -> pd.DataFrame:
    """Curve features of simulator scenes rendered in memory (no codec: the FFV1
    segments are lossless, so decoding gives these frames back).  Each night has its
    own lamp, exposure, drift, dead pixels and noise.
    """
    names = list(ss.CLASS_MIX)
    out = []
    for g in range(n_nights):
        rng = np.random.default_rng([seed, g])
        cls = rng.choice(names, per_night, p=[1 / 9, 1 / 9, 1 / 9, 1 / 3, 1 / 3])
        mix = ss.mix_names_for([{"class_name": c} for c in cls], scene, rng)
        starts = np.arange(per_night) * 6.0
        t = (starts[:, None] + np.linspace(1.0, 5.0, frames)[None, :]).ravel()
        feats = []
        for cam in (2, 3):
            sc = ss.SpectralRunScene.build(cam, CAM_SIZE[cam], t, starts, mix, rng,
                                           (seed, g, cam))
            imgs = np.stack([render_gray16(cam, i, 0.5 * i, scene=sc, index=i)
                             for i in range(len(t))])
            lay = sp.frame_layout(imgs[:16])
            f = sp.frame_features(imgs, lay)["features"]
            feats.append(np.nanmedian(f.reshape(per_night, frames, -1), axis=1))
        lab = np.array([LABEL[c] for c in cls])
        d = pd.DataFrame(np.hstack(feats), columns=sp.feature_names([2, 3]))
        d.insert(0, "cof_half_slip", [COF[x] + rng.normal(0, 0.01) for x in lab])
        d.insert(0, "friction_class", lab)
        d.insert(0, "night", f"night{g}")
        out.append(d)
    return pd.concat(out, ignore_index=True)


@pytest.fixture(scope="module")
def informative():
    return scene_curves("layers")


def test_informative_scene_beats_the_baselines(informative):
    ev = sp.evaluate(informative, sp.feature_names([2, 3]), n_permutations=30)
    assert ev["possible"] and ev["n_nights"] == 4
    assert ev["balanced_accuracy"] > 0.8
    assert ev["balanced_accuracy"] > ev["baseline_majority"]["balanced_accuracy"] + 0.3
    assert ev["balanced_accuracy"] > ev["baseline_prior"]["expected_balanced_accuracy"] + 0.3
    assert ev["brier"] < ev["baseline_prior"]["brier"]
    assert ev["permutation"]["p_value"] < 0.05 and not ev["chance_level"]
    assert sum(map(sum, ev["confusion_matrix"])) == len(informative)
    assert ev["cof_half_slip"]["mae"] < ev["cof_half_slip"]["mae_baseline_mean"]
    rel = ev["reliability"]
    assert sum(b["n"] for b in rel) == len(informative)


def test_no_information_scene_is_at_chance_level():
    ds = scene_curves("layers_no_information", seed=1)
    ev = sp.evaluate(ds, sp.feature_names([2, 3]), n_permutations=20)
    assert ev["chance_level"], ev["permutation"]
    # balanced accuracy within ~2.5 standard errors of chance (1/3 for three classes)
    se = np.sqrt((1 / 3) * (2 / 3) / (len(ds) / 3))
    assert abs(ev["balanced_accuracy"] - 1 / 3) < 2.5 * se
    assert ev["brier"] > ev["baseline_prior"]["brier"] - 0.05


def test_grouped_cv_keeps_test_nights_out_of_training():
    """Each night has one class and its own feature offset: a curve-wise split would
    learn the night and score ~1; grouped by night it cannot.
    """
    rng = np.random.default_rng(3)
    rows = []
    for g, cls in enumerate(["low", "medium", "high", "low", "medium", "high"]):
        x = rng.normal(0, 0.05, (15, 8)) + rng.normal(0, 3.0, 8)
        for v in x:
            rows.append({"night": f"n{g}", "friction_class": cls, "cof_half_slip": COF[cls],
                         **{f"f{i}": v[i] for i in range(8)}})
    ds = pd.DataFrame(rows)
    feats = [f"f{i}" for i in range(8)]
    from sklearn.model_selection import KFold, cross_val_predict

    leaky = cross_val_predict(sp._classifier(80, 8), ds[feats], ds["friction_class"],
                              cv=KFold(5, shuffle=True, random_state=0))
    assert (leaky == ds["friction_class"]).mean() > 0.95  # the trap is real
    ev = sp.evaluate(ds, feats, n_permutations=0)
    assert ev["balanced_accuracy"] < 0.6
    for f in ev["folds"]:
        assert len(f["test_groups"]) == 1 and f["n_train"] == len(ds) - f["n_test"]


def test_one_night_is_not_evaluated(informative):
    one = informative[informative["night"] == "night0"]
    ev = sp.evaluate(one, sp.feature_names([2, 3]), n_permutations=0)
    assert not ev["possible"] and "two nights" in ev["reason"]


def test_saved_model_reloads_with_identical_predictions(informative, tmp_path):
    ds = informative.assign(start_utc="", lat=np.nan, lon=np.nan, curve_id="x")
    m = sp.fit_model(ds, ["synthetic"], n_permutations=0)
    path = tmp_path / "model.json"
    sp.save_model(m, path)
    doc = json.loads(path.read_text())  # plain JSON: nothing to execute when loading
    assert doc["format"] == "trispec-spectral-model"
    assert doc["provenance"]["software"].startswith("trispec-process")
    assert doc["feature_definition"]["columns"] == sp.feature_names([2, 3])
    assert doc["evaluation"]["possible"]
    m2 = sp.load_model(path)
    rng = np.random.default_rng(0)
    X = np.vstack([ds[m.features].to_numpy(float),
                   rng.normal(0, 1, (20, len(m.features)))])
    X[3, 2] = np.nan
    a, b = m.predict(X), m2.predict(X)
    assert list(a[0]) == list(b[0]) and a[0][3] == ""
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(a[2], b[2])
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(sp.SpectralError, match="not a trispec spectral model"):
        sp.load_model(bad)
    doc["classifier"]["coef"] = doc["classifier"]["coef"][:1] + [[1.0]]
    bad.write_text(json.dumps(doc))
    with pytest.raises(sp.SpectralError):
        sp.load_model(bad)


# ------------------------------------------------------------------ simulator and CLI
def _cfg(scene: str, seed: int = 5) -> SimConfig:
    nights = (NightSpec("2008-10-14_hoekselijn", "hoekselijn", runs=1),
              NightSpec("2008-10-21_zeeuwselijn", "zeeuwselijn", runs=1))
    return SimConfig(seed=seed, nights=nights, run_duration_s=10.0, step_s=1.0,
                     realities=Realities.none(), video=False, spectral_video=True,
                     spectral_scene=scene, spectral_noise=0.05, frames_per_segment=120)


def _digest(root: Path) -> dict:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def e2e(tmp_path_factory):
    """Simulate -> run -> spectra train -> spectra predict on 2 nights x 1 run of ~14 s
    (sensor noise at 5 %: smaller, faster segments; the noise itself is exercised by
    the in-memory scene campaigns above).
    """
    root = tmp_path_factory.mktemp("spectral_e2e")
    res = simulate_campaign(root / "sim", _cfg("layers"))
    before = _digest(res.campaign_dir)
    out = root / "out"
    runner = CliRunner()
    r = runner.invoke(cli, ["run", str(res.campaign_dir), "-o", str(out), "-q", "--skip",
                            "clips,pictures,mcap,report,rheology"])
    assert r.exit_code == 0, r.output
    model = root / "models" / "spectral.json"
    r = runner.invoke(cli, ["spectra", "train", str(res.campaign_dir), str(out), "-o",
                            str(model), "--permutations", "5"])
    assert r.exit_code == 0, r.output
    r = runner.invoke(cli, ["spectra", "predict", str(res.campaign_dir), str(out),
                            "--model", str(model)])
    assert r.exit_code == 0, r.output
    return {"res": res, "out": out, "model": model, "before": before}


@pytest.mark.slow
def test_layers_scene_changes_only_the_spectral_segments(e2e, tmp_path):
    plain = simulate_campaign(tmp_path, _cfg("pattern"))
    a, b = _digest(plain.campaign_dir), e2e["before"]
    assert a.keys() == b.keys()
    diff = {k for k in a if a[k] != b[k]}
    assert diff and all(Path(k).parent.name in ("2", "3") for k in diff)
    assert (plain.truth_dir / "cycles.csv").read_bytes() == \
        (e2e["res"].truth_dir / "cycles.csv").read_bytes()
    with pytest.raises(ValueError, match="spectral_scene"):
        SimConfig(nights=_cfg("layers").nights, spectral_scene="nonsense",
                  spectral_video=True)


@pytest.mark.slow
def test_cli_train_and_predict_end_to_end(e2e):
    res, out, model = e2e["res"], e2e["out"], e2e["model"]
    assert _digest(res.campaign_dir) == e2e["before"]  # nothing written into the campaign
    doc = json.loads(model.read_text())
    ev = json.loads(model.with_name("spectral.eval.json").read_text())
    assert ev == doc["evaluation"] and ev["possible"] and ev["n_nights"] == 2
    assert "balanced accuracy" in model.with_name("spectral.eval.md").read_text()
    assert doc["provenance"]["campaigns"] == [str(res.campaign_dir)]
    beside = json.loads((out / "spectral_model.json").read_text())
    assert beside["evaluation"] == ev and beside["features"] == doc["feature_definition"][
        "columns"]
    pred = pd.read_csv(out / "spectral_friction.csv", dtype={"run": str},
                       keep_default_na=False)
    # one row per camera-2 frame of every run: wheel up and between cycles too
    runs = sorted(p.parent for p in res.campaign_dir.rglob("adcs.log"))
    assert len(pred) == sum(len(read_frame_log(r, 2).numbers) for r in runs)
    assert set(pred["predicted_class"]) <= {"low", "medium", "high"}
    p = pred[["p_low", "p_medium", "p_high"]].to_numpy(float)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-6)
    assert (pred["lat"] != "").mean() > 0.9
    inside = pred["measured_class"] != ""
    outside = ~inside
    assert inside.sum() > 100 and outside.sum() > 20
    # trained on these very curves: the frames inside them mostly get their class
    assert (pred.loc[inside, "measured_class"] == pred.loc[inside, "predicted_class"]
            ).mean() > 0.8
    with zipfile.ZipFile(out / "spectral.kmz") as z:
        kml = ET.fromstring(z.read("doc.kml"))
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    assert len(kml.findall(".//k:Placemark/k:LineString", ns)) >= 2


@pytest.mark.slow
def test_spectral_html_fragment(e2e):
    from trispec.reports.spectral import spectral_html

    pred = sp.predict_campaign(e2e["res"].campaign_dir, e2e["out"],
                               sp.load_model(e2e["model"]))
    m = sp.load_model(e2e["model"])
    frag = spectral_html(pred, m.evaluation, m.provenance)
    assert frag.startswith("<section") and frag.endswith("</section>")
    assert 'src="data:image/png;base64,' in frag and "balanced accuracy" in frag
    # the CSV read back gives the same section
    csv = pd.read_csv(e2e["out"] / "spectral_friction.csv", dtype={"run": str})
    assert spectral_html(csv, m.evaluation, m.provenance).count("<tr>") == frag.count("<tr>")
    from trispec.reports.spectral import _prepare

    np.testing.assert_array_equal(_prepare(csv)["utc_ns"].to_numpy(),
                                  pred["utc_ns"].to_numpy())  # read back in ns


@pytest.mark.slow
def test_unreadable_and_missing_segments_are_noted_not_fatal(e2e, tmp_path):
    res, out = e2e["res"], e2e["out"]
    run = sorted(p.parent for p in res.campaign_dir.rglob("adcs.log"))[0]
    full = sp.cached_frame_features(run, 2, sp.cache_path(out, run.parent.name, run.name, 2))
    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    (copy / "2" / "001.avi").write_bytes(b"\0garbage" * 1000)  # unreadable
    for seg in sorted((copy / "2").glob("*.avi"))[2:]:
        seg.unlink()  # later segments absent: their frames have no picture
    (copy / "3" / "001.avi").unlink()  # a missing middle segment
    notes = []
    d2 = sp.run_frame_features(copy, 2, notes=notes)
    d3 = sp.run_frame_features(copy, 3, notes=notes)
    lost2 = np.isnan(d2["features"][:, 0])
    assert lost2[:120].sum() == 0 and lost2[120:].all()
    np.testing.assert_array_equal(d2["features"][:120], full["features"][:120])
    lost3 = np.isnan(d3["features"][:, 0])
    assert lost3[120:240].all() and not lost3[:120].any() and not lost3[240:].all()
    assert any("001.avi is unreadable" in n for n in notes)
    assert any("001.avi is missing" in n for n in notes)
    shutil.rmtree(copy / "3")
    assert sp.run_frame_features(copy, 3, notes=notes) is None
    assert any("no video segments" in n for n in notes)


@pytest.mark.slow
def test_train_without_spectral_video_is_a_clear_error(e2e, tmp_path):
    camp = tmp_path / "campaign"
    shutil.copytree(e2e["res"].campaign_dir, camp,
                    ignore=shutil.ignore_patterns("2", "3"))
    r = CliRunner().invoke(cli, ["spectra", "train", str(camp), str(e2e["out"]), "-o",
                                 str(tmp_path / "m.json"), "--no-cache"])
    assert r.exit_code == 2
    assert "no camera gives spectral features" in r.output
    assert not (tmp_path / "m.json").exists()
    r = CliRunner().invoke(cli, ["spectra", "train", str(camp), str(e2e["out"]), "-o",
                                 str(camp / "m.json")])
    assert r.exit_code == 2 and "inside the campaign" in r.output


def test_simulate_cli_writes_spectral_scenes(tmp_path):
    from click.testing import CliRunner

    from trispec.cli import cli

    out = tmp_path / "sim"
    res = CliRunner().invoke(cli, ["simulate", str(out), "--nights", "1", "--runs-per-night",
                                   "1", "--duration-s", "12", "--no-video", "--realities",
                                   "none", "--spectral-scene", "layers_no_information", "-q"])
    assert res.exit_code == 0, res.output
    run = next((out / "campaign").glob("*/*/adcs.log")).parent
    assert list((run / "2").glob("*.avi")) and list((run / "3").glob("*.avi"))
    import json

    assert json.loads((out / "truth" / "config.json").read_text())["config"]["spectral_scene"] == \
        "layers_no_information"


# ------------------------------------------------------------------ hostile use of the CLI
def _spectra(*args):
    return CliRunner().invoke(cli, ["spectra", *map(str, args)])


def _copy_out(out: Path, dst: Path) -> Path:
    """OUT without the spectral prediction outputs (the feature cache is kept)."""
    shutil.copytree(out, dst, ignore=shutil.ignore_patterns("spectral_*", "spectral.kmz"))
    return dst


def test_model_file_errors_name_the_file_and_what_is_missing(informative, tmp_path):
    ds = informative.assign(start_utc="", lat=np.nan, lon=np.nan, curve_id="x")
    m = sp.fit_model(ds, ["synthetic"], n_permutations=0)
    # no permutation test: not shown better than chance, and said so
    assert m.evaluation["possible"] and "no permutation test" in sp.model_warning(m)
    one = sp.fit_model(ds[ds["night"] == "night0"], ["synthetic"], n_permutations=0)
    assert "not evaluated" in sp.model_warning(one)
    good = tmp_path / "m.json"
    sp.save_model(m, good)
    doc = json.loads(good.read_text())
    bad = tmp_path / "bad.json"

    def err(d):
        bad.write_text(json.dumps(d))
        with pytest.raises(sp.SpectralError) as ei:
            sp.load_model(bad)
        assert str(bad) in str(ei.value)
        return str(ei.value)

    assert "missing feature_definition" in err({k: v for k, v in doc.items()
                                                if k != "feature_definition"})
    fd = dict(doc["feature_definition"], columns=doc["feature_definition"]["columns"][:3])
    assert "columns" in err(dict(doc, feature_definition=fd))
    # consistent columns (vis only) but estimators for 24 features: the shape mismatch
    fd = dict(doc["feature_definition"], columns=sp.feature_names([2]))
    assert "expects 24 features" in err(dict(doc, feature_definition=fd))
    clf = {k: v for k, v in doc["classifier"].items() if k != "scale"}
    assert "'scale' missing" in err(dict(doc, classifier=clf))
    # the cache is never written inside the run it describes
    run = tmp_path / "campaign" / "night" / "run"
    run.mkdir(parents=True)
    with pytest.raises(sp.SpectralError, match="inside the campaign"):
        sp.cached_frame_features(run, 2, run / "cache.npz")
    with pytest.raises(sp.SpectralError, match="inside the campaign"):
        sp.cached_frame_features(run, 2, tmp_path / "campaign" / "c.npz",
                                 campaign=tmp_path / "campaign")
    assert [p.name for p in (tmp_path / "campaign").rglob("*")] == ["night", "run"]


@pytest.mark.slow
def test_train_refuses_paths_inside_the_campaign_and_duplicate_pairs(e2e, tmp_path):
    camp, out = e2e["res"].campaign_dir, e2e["out"]
    m = tmp_path / "m.json"
    link = tmp_path / "link"
    link.symlink_to(camp, target_is_directory=True)
    for o, model in ((camp / "sub", m), (link / "sub", m), (out, link / "m.json"),
                     (out, camp / "night.eval")):
        r = _spectra("train", camp, o, "-o", model)
        assert r.exit_code == 2 and "inside the campaign" in r.output, r.output
    r = _spectra("train", camp, out, link, out, "-o", m)  # the same pair, once via a link
    assert r.exit_code == 2 and "given twice" in r.output
    assert not m.exists() and _digest(camp) == e2e["before"]


@pytest.mark.slow
def test_train_refuses_to_overwrite_a_pipeline_output(e2e, tmp_path):
    camp, out = e2e["res"].campaign_dir, e2e["out"]
    before = (out / "classifier.csv").read_bytes()
    r = _spectra("train", camp, out, "-o", out / "classifier.csv")
    assert r.exit_code == 2 and "pipeline output" in r.output
    assert (out / "classifier.csv").read_bytes() == before
    other = tmp_path / "notes.json"
    other.write_text('{"mine": 1}\n')
    r = _spectra("train", camp, out, "-o", other)
    assert r.exit_code == 2 and "not a trispec spectral model" in r.output
    assert other.read_text() == '{"mine": 1}\n'
    assert not (tmp_path / "notes.eval.json").exists()


@pytest.mark.slow
def test_train_checks_that_out_was_made_from_the_campaign(e2e, tmp_path):
    camp = e2e["res"].campaign_dir
    out = _copy_out(e2e["out"], tmp_path / "out")
    man = json.loads((out / "manifest.json").read_text())
    run_id = sorted(man["runs"])[0]
    inputs = man["runs"][run_id]["inputs"]
    big = next(k for k in sorted(inputs) if k.endswith(".avi"))
    small = next(k for k in sorted(inputs) if k.endswith("adcs.log"))
    m = tmp_path / "m.json"
    for key, field, value in ((big, "size", inputs[big]["size"] + 1),
                              (small, "sha256", "0" * 64)):
        doc = json.loads(json.dumps(man))
        doc["runs"][run_id]["inputs"][key][field] = value
        (out / "manifest.json").write_text(json.dumps(doc))
        r = _spectra("train", camp, out, "-o", m)
        assert r.exit_code == 2 and "not made from" in r.output, r.output
        assert str(camp / key) in r.output  # names the mismatching file
    (out / "manifest.json").unlink()
    r = _spectra("train", camp, out, "-o", m)
    assert r.exit_code == 2 and "--no-check" in r.output and "missing" in r.output
    assert not m.exists()
    # --no-check trains, says what was not checked; --permutations 0: "not tested"
    r = _spectra("train", camp, out, "-o", m, "--no-check", "--permutations", "0")
    assert r.exit_code == 0, r.output
    assert "not checked" in r.output and "WARNING" in r.output
    md = m.with_name("m.eval.md").read_text()
    assert "not tested" in md and "p = " not in md
    # the model is not shown better than chance: predict says so loudly, everywhere
    r = _spectra("predict", camp, out, "--model", m)
    assert r.exit_code == 0, r.output
    assert "WARNING" in r.stderr and "not shown better than chance" in r.stderr
    assert "not shown better than chance" in json.loads(
        (out / "spectral_model.json").read_text())["warning"]
    with zipfile.ZipFile(out / "spectral.kmz") as z:
        desc = ET.fromstring(z.read("doc.kml")).find(
            "k:Document/k:description", {"k": "http://www.opengis.net/kml/2.2"}).text
    assert desc.startswith("WARNING") and "m.json" in desc
    assert _digest(camp) == e2e["before"]


@pytest.mark.slow
def test_interrupted_train_and_predict_leave_nothing_half_written(e2e, tmp_path,
                                                                  monkeypatch):
    import trispec.cli.spectra as cs
    import trispec.reports.spectral as rs

    camp = e2e["res"].campaign_dir
    out = _copy_out(e2e["out"], tmp_path / "out")

    def ctrl_c(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(rs, "build_spectral_kml", ctrl_c)  # inside the KMZ writer
    r = _spectra("predict", camp, out, "--model", e2e["model"])
    assert r.exit_code == 130 and "interrupted" in r.stderr, r.output
    assert not (out / "spectral.kmz").exists() and not (out / "spectral_model.json").exists()
    monkeypatch.setattr(cs, "_eval_markdown", ctrl_c)  # between evaluation and model
    m = tmp_path / "models" / "m.json"
    r = _spectra("train", camp, out, "-o", m, "--permutations", "0")
    assert r.exit_code == 130 and "interrupted" in r.stderr and not m.exists()
    assert not [p for p in tmp_path.rglob("*.tmp")]  # no temporary file left behind


@pytest.mark.slow
def test_report_shows_the_spectral_prediction_after_the_next_run(e2e, tmp_path):
    """After ``spectra predict`` the next ``run`` (nothing reprocessed) puts measured vs
    predicted along the track into the report."""
    import shutil

    out = tmp_path / "out"
    shutil.copytree(e2e["out"], out)
    r = CliRunner().invoke(cli, ["run", str(e2e["res"].campaign_dir), "-o", str(out), "-q",
                                 "--skip", "clips,pictures,mcap,rheology"])
    assert r.exit_code == 0, r.output
    index = (out / "report" / "index.html").read_text(encoding="utf-8")
    assert "Friction from the spectral cameras" in index
    assert "spectral_friction.csv" in index and "data:image/png;base64," in index
