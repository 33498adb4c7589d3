"""Shared, once-per-session simulated campaign for the tests of ``trispec.reports``.

pytest registers a session fixture per test module that imports it, so the campaign
and its outputs are cached here at module level instead (made once per process).
"""

from __future__ import annotations

import dataclasses
import types
from html.parser import HTMLParser
from pathlib import Path

import pandas as pd

from trispec.simulator import SimConfig, simulate_campaign

#: Part-C realities that touch the video: dropped frames, a missing and an unreadable
#: camera-1 segment (the force/speed realities would make the curves invalid).
VIDEO_REALITIES = "dropped_frames,missing_avi_segment,unreadable_avi_segment"

_CACHE: dict = {}


def simulated(tmp_path_factory, key: str = "video"):
    """(SimResult, fresh results, classifier DataFrame, out dir) of a small campaign.

    One night, two runs of 40 s, camera-1 video in segments of 100 frames (so that
    clips cross segment boundaries), every output written by ``run_campaign``.
    The second item has ``campaign`` and ``runs``: the runs processed again here with
    :func:`~trispec.pipeline.run.process_run` (the campaign result of the runner
    may hold light stored records without signals and curves).
    """
    if key in _CACHE:
        return _CACHE[key]
    from trispec.process import process_campaign as run_campaign

    root = tmp_path_factory.mktemp(f"reports_{key}")
    cfg = SimConfig.from_options(seed=3, nights=1, runs_per_night=2, duration_s=40.0,
                                 realities=VIDEO_REALITIES, video=True)
    cfg = dataclasses.replace(cfg, frames_per_segment=100)
    sim = simulate_campaign(root / "sim", cfg)
    out = root / "out"
    result = run_campaign(sim.campaign_dir, out, clip_mode="overlay")  # the burned-in text is tested
    df = pd.read_csv(out / "classifier.csv", dtype={"run": str})
    _CACHE[key] = (sim, fresh_results(result), df, out)
    return _CACHE[key]


def fresh_results(result):
    """``campaign`` and freshly processed ``runs`` (with signals and curves)."""
    from trispec.pipeline.run import process_run

    runs = [process_run(spec, result.campaign.calibration, result.config)
            for spec in result.campaign.runs]
    return types.SimpleNamespace(campaign=result.campaign, runs=runs, config=result.config,
                                 predictions=result.predictions)


def run_dir(out: Path, night: str, run: str) -> Path:
    """``OUT/<night>/<run>``."""
    return Path(out) / night / str(run)


SAMPLE_CAMPAIGN = Path(__file__).resolve().parents[1] / "sample_data" / "campaign"


def sample_output(tmp_path_factory, skip=frozenset({"clips", "mcap"})):
    """(CampaignResult, classifier DataFrame, out dir) of ``sample_data/campaign``.

    The sample holds invalid curves (one run has every part-C reality on).
    """
    key = ("sample", frozenset(skip))
    if key in _CACHE:
        return _CACHE[key]
    from trispec.process import process_campaign as run_campaign

    out = tmp_path_factory.mktemp("reports_sample") / "out"
    result = run_campaign(SAMPLE_CAMPAIGN, out, skip=frozenset(skip))
    df = pd.read_csv(out / "classifier.csv", dtype={"run": str})
    _CACHE[key] = (fresh_results(result), df, out)
    return _CACHE[key]


class Page(HTMLParser):
    """Collects images, links, headings and tables of a page."""

    def __init__(self):
        super().__init__()
        self.images, self.links, self.headings, self.tables = [], [], [], []
        self._tag = None
        self._row = None
        self._cell = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.images.append(a)
        elif tag == "a":
            self.links.append(a.get("href"))
        elif tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th"):
            self._cell = ""
        self._tag = tag

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._row is not None:
            self._row.append(self._cell)
            self._cell = None
        elif tag == "tr" and self._row is not None and self.tables:
            self.tables[-1].append(self._row)
            self._row = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data
        if self._tag in ("h1", "h2"):
            self.headings.append(data.strip())


def _hrefs_of_kml(text: str):
    """Every link of a KML document: Icon hrefs and the href/src of balloon HTML."""
    import re
    import xml.etree.ElementTree as ET

    root = ET.fromstring(text)
    ns = "{http://www.opengis.net/kml/2.2}"
    out = [el.text for el in root.iter(f"{ns}href") if el.text]
    for el in root.iter(f"{ns}description"):
        p = Page()
        p.feed(el.text or "")
        out += [x for x in p.links if x] + [i.get("src") for i in p.images if i.get("src")]
        out += re.findall(r"(?:href|src)=\"(http[^\"]+)\"", el.text or "")
    return out


def dead_links(out: Path) -> list[str]:
    """Links of the report pages, ``campaign.kml`` (and its layers file) and the KMZ's
    documents (``doc.kml``, ``layers.kml``) that do not
    resolve, as Google Earth and a browser resolve them (a KMZ's relative links inside
    the archive, ``../`` next to it; ``x.kmz/member`` inside that KMZ), and any link
    leaving the machine (``http``).
    """
    import zipfile
    from urllib.parse import unquote

    out = Path(out)
    bad = []
    kmz = out / "campaign.kmz"
    members = set(zipfile.ZipFile(kmz).namelist()) if kmz.is_file() else set()

    def check(href, base: Path, where, in_kmz=False):
        if href.startswith(("data:", "#", "mailto:")):
            return
        if "://" in href:
            bad.append(f"{where}: {href} (leaves the machine)")
            return
        h = unquote(href.split("#")[0])
        if in_kmz and not h.startswith("../"):
            if h not in members:
                bad.append(f"{where}: {href} (not in the KMZ)")
            return
        if in_kmz:
            h = h[3:]
        if ".kmz/" in h:
            name, member = h.split(".kmz/", 1)
            if not (base / f"{name}.kmz").is_file() or member not in members:
                bad.append(f"{where}: {href}")
            return
        if not (base / h).exists():
            bad.append(f"{where}: {href}")

    for page in sorted((out / "report").glob("*.html")):
        p = Page()
        p.feed(page.read_text(encoding="utf-8"))
        for href in [x for x in p.links if x] + [i.get("src") for i in p.images]:
            check(href, page.parent, page.name)
    for name in ("campaign.kml", "campaign_layers.kml"):
        if (out / name).is_file():
            for href in _hrefs_of_kml((out / name).read_text(encoding="utf-8")):
                check(href, out, name)
    for member in sorted(m for m in members if m.endswith(".kml")):  # doc.kml, layers.kml
        doc = zipfile.ZipFile(kmz).read(member).decode("utf-8")
        for href in _hrefs_of_kml(doc):
            check(href, out, f"campaign.kmz/{member}", in_kmz=True)
    return bad
