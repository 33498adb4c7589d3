"""``run --skip``: exactly the named outputs are left out, the others are the same."""

from __future__ import annotations

import pytest
from click.testing import CliRunner
import pandas as pd
from reports_helpers import dead_links, simulated

from trispec.cli import cli

KINDS = {
    "clips": lambda rel: rel.parts[-2:-1] == ("clips",) and rel.suffix in (".avi", ".srt"),
    "pictures": lambda rel: rel.parts[-2:-1] == ("curves",) and rel.suffix == ".png",
    "mcap": lambda rel: rel.suffix == ".mcap",
    "report": lambda rel: rel.parts[0] == "report",
}
#: Files that record when or how they were made, or embed or link skipped outputs
#: (checked below: no dead link, and classifier.csv equal but for the path column).
VOLATILE = {"manifest.json", "campaign.kmz", "campaign.kml", "classifier.csv"}
#: The classifier.csv path column of each skippable per-curve output.
PATH_COLUMN = {"clips": "clip_path", "pictures": "picture_path"}


def _files(root):
    return {p.relative_to(root): p for p in root.rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    return simulated(tmp_path_factory)


@pytest.mark.parametrize("skip", [("clips", "mcap"), ("pictures", "report")])
def test_skip_leaves_out_exactly_those(sim, tmp_path, skip):
    simres, _, _, full = sim
    out = tmp_path / "out"
    # the reference was made by process_campaign, whose clips are burned-in overlays
    res = CliRunner().invoke(cli, ["run", str(simres.campaign_dir), "-o", str(out), "-q",
                                   "--clips", "overlay", "--skip", ",".join(skip)])
    assert res.exit_code == 0, res.output
    have, ref = _files(out), _files(full)
    for kind, is_kind in KINDS.items():
        n_ref = sum(map(is_kind, ref))
        n_have = sum(map(is_kind, have))
        assert n_ref > 0
        assert n_have == (0 if kind in skip else n_ref), kind
    expected = {rel for rel in ref if not any(KINDS[k](rel) for k in skip)}
    assert set(have) == expected
    for rel in expected:
        if rel.name not in VOLATILE and not (rel.parts[0] == "report"
                                             and rel.suffix == ".html"):
            assert have[rel].read_bytes() == ref[rel].read_bytes(), rel
    assert dead_links(out) == []
    a = pd.read_csv(out / "classifier.csv", dtype=str, keep_default_na=False)
    b = pd.read_csv(full / "classifier.csv", dtype=str, keep_default_na=False)
    gone = [PATH_COLUMN[k] for k in skip if k in PATH_COLUMN]
    for col in gone:
        assert (a[col] == "").all() and (b[col] != "").any(), col
    pd.testing.assert_frame_equal(a.drop(columns=gone), b.drop(columns=gone))
    import zipfile

    members = zipfile.ZipFile(out / "campaign.kmz").namelist()
    ref_members = zipfile.ZipFile(full / "campaign.kmz").namelist()
    # the KMZ packs the pictures only when they were drawn
    assert members == (["doc.kml", "layers.kml", "files/circle.png", "files/legend.png"]
                       if "pictures" in skip else ref_members)
    assert len(ref_members) > 1


def test_bad_skip_value(sim, tmp_path):
    simres = sim[0]
    res = CliRunner().invoke(cli, ["run", str(simres.campaign_dir), "-o", str(tmp_path / "o"),
                                   "--skip", "clips,videos"])
    assert res.exit_code != 0
    assert "videos" in res.output and "allowed" in res.output.lower()
