"""Hostile campaign layouts: raw data never written or deleted, unique run identities."""

from __future__ import annotations

import hashlib
import html as html_mod
import os
import shutil
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner
from reports_helpers import Page

from trispec.cli import cli
from trispec.ingest.campaign import discover_campaign
from trispec.manifest import remove_run_outputs, remove_stale_temporaries
from trispec.simulator import SimConfig, simulate_campaign

QUICK = ["--skip", "pictures,clips,mcap,rheology"]


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """A simulated campaign of one night with one 20 s run: (campaign dir, night, run)."""
    root = tmp_path_factory.mktemp("hostile_base")
    cfg = SimConfig.from_options(seed=3, nights=1, runs_per_night=1, duration_s=20,
                                 realities="none", video=False)
    simulate_campaign(root, cfg)
    camp = root / "campaign"
    (run,) = [p.parent for p in camp.rglob("adcs.log")]
    return camp, run.parent.name, run.name


def _snapshot(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def _copy_run(src_campaign: Path, night: str, run: str, dst_night: Path, dst_run: str):
    dst_night.mkdir(parents=True, exist_ok=True)
    shutil.copytree(src_campaign / night / run, dst_night / dst_run)
    cal = src_campaign / night / "calibration.toml"
    if cal.is_file() and not (dst_night / "calibration.toml").exists():
        shutil.copy2(cal, dst_night / "calibration.toml")


def _run(campaign: Path, out: Path, *extra):
    return CliRunner().invoke(cli, ["run", str(campaign), "-o", str(out), "-q", *QUICK,
                                    *extra])


def _hostile(base, tmp_path):
    """OUT/N is the campaign; it holds night N with run R and night R with run R.

    The outputs of N/R would go to OUT/N/R, which is the raw night R.
    """
    src, night, run = base
    out = tmp_path / "out"
    camp = out / night
    camp.mkdir(parents=True)
    shutil.copy2(src / "calibration.toml", camp / "calibration.toml")
    _copy_run(src, night, run, camp / night, run)
    _copy_run(src, night, run, camp / run, run)
    return out, camp


def test_campaign_inside_out_named_like_a_night_is_refused(base, tmp_path):
    out, camp = _hostile(base, tmp_path)
    before = _snapshot(camp)
    for _attempt in range(2):  # and again (a second invocation would redo the runs)
        res = _run(camp, out)
        assert res.exit_code == 2, res.output
        assert str(camp) in res.output and "campaign" in res.output
        assert _snapshot(camp) == before
    assert not (out / "manifest.json").exists()


def test_campaign_inside_out_under_report_name_is_refused(base, tmp_path):
    src, night, run = base
    out = tmp_path / "out"
    camp = out / "report"
    shutil.copytree(src, camp)
    before = _snapshot(camp)
    res = _run(camp, out, "--skip", "report")
    assert res.exit_code == 2, res.output
    assert str(out / "report") in res.output
    assert _snapshot(camp) == before


def test_campaign_inside_out_elsewhere_still_works(base, tmp_path):
    src, night, run = base
    out = tmp_path / "out"
    camp = out / "raw"
    shutil.copytree(src, camp)
    before = _snapshot(camp)
    for _ in range(2):
        res = _run(camp, out, "--force")
        assert res.exit_code == 0, res.output
    assert _snapshot(camp) == before
    assert (out / night / run / "run.json").is_file()


def test_output_symlinked_into_the_campaign_is_refused(base, tmp_path):
    src, night, run = base
    camp = tmp_path / "campaign"
    shutil.copytree(src, camp)
    out = tmp_path / "out"
    out.mkdir()
    os.symlink(camp / night, out / night)  # OUT/<night> -> the raw night
    before = _snapshot(camp)
    res = _run(camp, out)
    assert res.exit_code == 2, res.output
    assert str(camp) in res.output
    assert _snapshot(camp) == before


def test_removers_refuse_the_campaign(base, tmp_path):
    out, camp = _hostile(base, tmp_path)
    src, night, run = base
    before = _snapshot(camp)
    with pytest.raises(ValueError, match="campaign"):
        remove_run_outputs(out, night, run, camp)  # OUT/N/R is the raw night R
    with pytest.raises(ValueError):
        remove_run_outputs(tmp_path, "out", night, camp)  # contains the campaign
    link = tmp_path / "linked"
    os.symlink(camp, link)
    with pytest.raises(ValueError):
        remove_run_outputs(link, night, run, camp)  # through a symbolic link
    stale = camp / night / run / ".adcs.log.x.tmp"
    stale.write_text("raw")
    before[str(stale.relative_to(camp))] = hashlib.sha256(b"raw").hexdigest()
    with pytest.raises(ValueError):
        remove_stale_temporaries(camp / night, camp)
    assert remove_stale_temporaries(out, camp) == 0
    assert _snapshot(camp) == before


def test_same_night_and_run_under_two_sites_is_refused(base, tmp_path):
    src, night, run = base
    camp = tmp_path / "campaign"
    camp.mkdir()
    shutil.copy2(src / "calibration.toml", camp / "calibration.toml")
    _copy_run(src, night, run, camp / "siteA" / night, run)
    _copy_run(src, night, run, camp / "siteB" / night, run)
    with pytest.raises(ValueError) as exc:
        discover_campaign(camp)
    a, b = camp / "siteA" / night / run, camp / "siteB" / night / run
    assert str(a) in str(exc.value) and str(b) in str(exc.value)
    out = tmp_path / "out"
    res = _run(camp, out)
    assert res.exit_code == 2, res.output
    assert str(a) in res.output and str(b) in res.output
    assert not (out / "classifier.csv").exists()


def test_nights_with_the_same_sanitised_name_get_their_own_pages(tmp_path):
    cfg = SimConfig.from_options(seed=3, nights=2, runs_per_night=1, duration_s=20,
                                 realities="none", video=False)
    simulate_campaign(tmp_path / "sim", cfg)
    camp = tmp_path / "sim" / "campaign"
    old = sorted(p.parent.parent for p in camp.rglob("adcs.log"))
    assert len(old) == 2
    names = ["night a", "night_a"]
    for src, name in zip(old, names, strict=True):
        src.rename(camp / name)
    # night_a gets a second run: the two nights have different curve counts
    (first,) = [p for p in (camp / "night_a").iterdir() if p.is_dir()]
    shutil.copytree(first, camp / "night_a" / "zz_copy")
    out = tmp_path / "out"
    res = _run(camp, out)
    assert res.exit_code == 0, res.output
    df = pd.read_csv(out / "classifier.csv", dtype={"night": str, "run": str})
    valid = df[df["valid"].astype(str).str.lower() == "true"]
    counts = {n: int((valid["night"] == n).sum()) for n in names}
    assert counts["night_a"] > counts["night a"] > 0
    pages = sorted((out / "report").glob("night_*.html"))
    assert len(pages) == 2, pages
    index = (out / "report" / "index.html").read_text(encoding="utf-8")
    seen, images = set(), []
    for name in names:
        hits = [p for p in pages
                if f"<title>Night {html_mod.escape(name)}</title>" in p.read_text("utf-8")]
        assert len(hits) == 1, (name, hits)
        assert f"href='{hits[0].name}'" in index
        page = Page()
        page.feed(hits[0].read_text(encoding="utf-8"))
        t53 = next(t for t in page.tables if t and t[0] and t[0][0] == "class")
        assert sum(int(r[2]) for r in t53[1:]) == counts[name]
        seen.add(hits[0].name)
        images.append({i.get("src", "") for i in page.images
                       if not i.get("src", "").startswith("data:")})
    assert len(seen) == 2
    assert not (images[0] & images[1])  # each page's own plots
    # a file-safe name keeps the plain contract name
    assert (out / "report" / "night_night_a.html").is_file()
