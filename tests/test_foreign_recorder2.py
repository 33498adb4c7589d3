"""The pipeline on campaigns of a second independent recorder (``foreign_recorder2.py``).

The recorder was written from the format contract alone, blind to our simulator and
pipeline, with its own friction laws and realities (see its docstring). Its first
campaigns, processed by the code before commit 817667d, found a normal force 4 % low
after short wheel lifts (C3), an Fx zero of 12-16 N on departing / accelerating runs that
biased ``cof_half_slip`` by 0.02 (C3, C4), and a position 120 m off for a cycle in a GPS
outage running to the end of the run on an arc (C1). Each bound below is set just outside
what the code achieves now; the measured value is in the comment beside it, the value the
old code gave where it fails the bound.

``trispec-process run`` runs in-process on campaigns generated into a temporary directory;
the recorder's truth lies beside each campaign, never inside it.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import cv2
import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from lxml import etree
from pyproj import Geod

import foreign_recorder2 as rec
from trispec.cli import cli
from trispec.pipeline.config import Config

GEOD = Geod(ellps="WGS84")
KML_NS = {"k": "http://www.opengis.net/kml/2.2"}
SKIP = "pictures,clips,mcap,report,rheology"
SKIP_WITH_CLIPS = "pictures,mcap,report,rheology"


def _seconds(col):
    t = pd.to_datetime(pd.Series(col), utc=True, format="ISO8601")
    return (t - pd.Timestamp("1970-01-01", tz="UTC")).dt.total_seconds().to_numpy()


def _metres(lat1, lon1, lat2, lon2):
    return GEOD.inv(np.asarray(lon1, float), np.asarray(lat1, float),
                    np.asarray(lon2, float), np.asarray(lat2, float))[2]


def load(out, truth):
    """Truth and classifier rows of the same cycles, aligned on the truth's index.

    Each truth cycle is matched with the classifier row of its run starting nearest
    (< 1 s); every truth cycle must be found and the classifier must hold no other row.
    """
    out = Path(out)
    cls = pd.read_csv(out / "classifier.csv", dtype={"run": str, "night": str,
                                                      "curve_id": str})
    cls["t0"], cls["t1"] = _seconds(cls["start_utc"]), _seconds(cls["stop_utc"])
    cls["valid_b"] = cls["valid"].astype(str).str.lower() == "true"
    truth = truth.reset_index(drop=True)
    idx = []
    for _, r in truth.iterrows():
        g = cls[(cls["night"] == r["night"]) & (cls["run"] == r["run"])]
        d = (g["t0"] - r["t_start"]).abs()
        assert len(g) and d.min() < 1.0, f"cycle {r['night']}/{r['run']} #{r['k']} not found"
        idx.append(d.idxmin())
    assert len(set(idx)) == len(idx) == len(cls), "classifier rows are not the truth's cycles"
    c = cls.loc[idx].reset_index(drop=True)
    return SimpleNamespace(t=truth, c=c, out=out)


def _process(tmp_path_factory, name, make, skip):
    base = tmp_path_factory.mktemp(name)
    truth = make(str(base / "campaign"), str(base / "truth.csv"))
    out = base / "out"
    res = CliRunner().invoke(cli, ["run", str(base / "campaign"), "-o", str(out), "-q",
                                   "--skip", skip])
    assert res.exit_code == 0, res.output
    assert "Traceback" not in res.output, res.output
    return load(out, truth)


@pytest.fixture(scope="module")
def c1(tmp_path_factory):
    return _process(tmp_path_factory, "f2_c1", rec.make_c1, SKIP_WITH_CLIPS)


@pytest.fixture(scope="module")
def c3(tmp_path_factory):
    return _process(tmp_path_factory, "f2_c3", rec.make_c3, SKIP)


@pytest.fixture(scope="module")
def c4(tmp_path_factory):
    return _process(tmp_path_factory, "f2_c4", rec.make_c4, SKIP)


# ---------------- checks (plain functions: also run on stored outputs of older code) ----

def check_all_valid(m, except_runs=()):
    keep = ~m.t["run"].isin(except_runs)
    bad = m.c.loc[keep & ~m.c["valid_b"], ["curve_id", "reject_reason"]]
    assert bad.empty, bad


def check_normal_force(m, rel):
    v = m.c["valid_b"]
    e = (m.c.loc[v, "normal_force_n"] / m.t.loc[v, "fz_set"] - 1.0).abs()
    assert e.max() <= rel, (e.max(), m.c.loc[e.idxmax(), "curve_id"])


def check_cof_half(m, tol):
    v = m.c["valid_b"]
    e = (m.c.loc[v, "cof_half_slip"] - m.t.loc[v, "cof_half_slip"]).abs()
    assert e.max() <= tol, (e.max(), m.c.loc[e.idxmax(), "curve_id"])


def check_fx_zero(m, runs, tol):
    sel = m.t["run"].isin(runs)
    assert sel.any()
    e = m.c.loc[sel, "fx_zero_n"].abs()
    assert e.max() <= tol, (e.max(), m.c.loc[e.idxmax(), "curve_id"])


def check_notes(m, night, run, text):
    notes = json.loads((m.out / night / run / "run.json").read_text())["notes"]
    assert any(text in n for n in notes), notes


def check_times(m, tol_s):
    e0 = np.abs(m.c["t0"] - m.t["t_start"])
    e1 = np.abs(m.c["t1"] - m.t["t_stop"])
    assert max(e0.max(), e1.max()) <= tol_s, (e0.max(), e1.max())


def check_positions(m, tol_fix_m, tol_outage_m):
    has = m.t["lat"].notna()
    # no position without GPS
    assert m.c.loc[~has, "lat"].isna().all() and m.c.loc[~has, "lon"].isna().all()
    assert m.c.loc[has, "lat"].notna().all(), m.c.loc[has & m.c["lat"].isna(), "curve_id"]
    d = pd.Series(_metres(m.t.loc[has, "lat"], m.t.loc[has, "lon"],
                          m.c.loc[has, "lat"], m.c.loc[has, "lon"]), index=m.t.index[has])
    out = m.t.loc[has, "gps_outage"].astype(bool)
    assert out.any() and (~out).any()
    assert d[~out].max() <= tol_fix_m, d[~out].max()
    assert d[out].max() <= tol_outage_m, (d[out].max(), m.c.loc[d[out].idxmax(), "curve_id"])


def check_distance(m, tol_m):
    e = (m.c["distance_m"] - m.t["distance_m"]).abs()
    assert e.max() <= tol_m, (e.max(), m.c.loc[e.idxmax(), "curve_id"])


def check_frames(m, tol):
    for cam in (1, 2, 3):
        for end in ("start", "stop"):
            col = f"frame{cam}_{end}"
            tv = pd.to_numeric(m.t[col].replace("", np.nan), errors="coerce")
            cv = pd.to_numeric(m.c[col], errors="coerce")
            # a camera without a log: empty columns
            assert cv[tv.isna()].isna().all(), (col, m.c.loc[tv.isna() & cv.notna(), "curve_id"])
            assert cv[tv.notna()].notna().all(), col
            e = (cv - tv)[tv.notna()].abs()
            if len(e):
                assert e.max() <= tol, (col, e.max(), m.c.loc[e.idxmax(), "curve_id"])


def check_tsv(m, min_rows):
    for _, c in m.c.iterrows():
        p = m.out / c["night"] / c["run"] / "curves" / f"{c['curve_id'][-4:]}.tsv"
        with open(p) as fh:
            assert fh.readline().rstrip("\r\n") == "slip_pct\tcof", p
        s = pd.read_csv(p, sep="\t")["slip_pct"].to_numpy()
        neg = np.flatnonzero(s < -0.5)          # traction half, then braking half
        split = neg[0] if len(neg) else len(s)
        assert min(split, len(s) - split) >= min_rows, (p, split, len(s) - split)
        assert (s[split:] > 0.5).sum() <= 5, p


def _clip_frames(path):
    cap = cv2.VideoCapture(str(path))
    fns = []
    while True:
        ok, im = cap.read()
        if not ok:
            break
        fns.append(rec.decode_barcode(im))
    cap.release()
    return fns


def _words(v):
    return [] if pd.isna(v) else str(v).split()


def check_clips(m):
    """Camera-1 clips: the cycle's frames in order, placeholders (no barcode, 0) for
    frames of a missing segment, as many frames as the log holds in the cycle.
    """
    has = m.t["clip_frames_expected"].notna() if "clip_frames_expected" in m.t else None
    assert has is not None and has.any()
    n_missing_seg = 0
    for i in m.t.index[has]:
        r, c = m.t.loc[i], m.c.loc[i]
        clip = m.out / c["night"] / c["run"] / "clips" / f"{c['curve_id'][-4:]}.avi"
        assert clip.exists() and clip.with_suffix(".srt").exists(), clip
        fns = _clip_frames(clip)
        real = [x for x in fns if x != 0]
        avail = [int(x) for x in _words(r["clip_avail"])]
        n_all = len(_words(r["clip_all"]))
        assert real == avail, (clip, real[:3], avail[:3], len(real), len(avail))
        assert len(fns) == n_all, (clip, len(fns), n_all)
        n_missing_seg += bool(r["clip_in_missing_segment"])
    assert n_missing_seg >= 1  # the realities are still there


def check_kml(m, tol_m):
    """One Point Placemark per valid curve with a position (lon,lat within ``tol_m``)."""
    doc = etree.parse(str(m.out / "campaign.kml")).getroot()
    pts = {}
    for p in doc.findall(".//k:Placemark", KML_NS):
        cid = p.findtext(".//k:SimpleData[@name='curve_id']", namespaces=KML_NS)
        co = p.findtext("k:Point/k:coordinates", namespaces=KML_NS)
        if cid is None or co is None:
            continue
        assert cid not in pts, f"two Point placemarks for {cid}"
        pts[cid] = tuple(map(float, co.strip().split(",")[:2]))
    want = m.c[m.c["valid_b"] & m.c["lat"].notna()].set_index("curve_id")
    assert set(pts) == set(want.index), sorted(set(pts) ^ set(want.index))
    lon = np.array([pts[k][0] for k in want.index])
    lat = np.array([pts[k][1] for k in want.index])
    d = _metres(lat, lon, want["lat"], want["lon"])
    assert d.max() <= tol_m, d.max()


# ---------------- C3: short vs long wheel lifts, a departure ----------------

def test_c3_lifts_and_departure(c3):
    check_all_valid(c3)                        # 15 of 15
    check_normal_force(c3, 0.005)              # 0.10 % now; old code 4.2 % (short lifts)
    check_cof_half(c3, 0.006)                  # 0.0026 now; old 0.023 (departure)
    check_fx_zero(c3, ["000100", "000200", "000300"], 2.0)   # 0.86 N now; old 12.5 N
    check_notes(c3, "2026-11-03_gaps", "000300", "fitted in slip")


# ---------------- C4: 32 km/h constant / accelerating / braking ----------------

def test_c4_acceleration(c4):
    # the braking run ends its cycle at 14.7 km/h, under min_train_speed_kmh: rejected
    assert Config().min_train_speed_kmh > 32 - 0.8 * 6 * 3.6
    brk = c4.c[c4.t["run"] == "000103"]
    assert (~brk["valid_b"]).all() and (brk["reject_reason"] == "too_slow").all()
    check_all_valid(c4, except_runs=("000103",))           # 7 of 7
    check_fx_zero(c4, ["000101", "000102", "000104"], 3.0)  # 1.07 N now; old 16.4 N
    check_cof_half(c4, 0.008)                  # 0.0052 now (drifting 000105); old 0.016
    check_normal_force(c4, 0.005)              # 0.06 % now
    check_notes(c4, "2026-11-04_accel", "000102", "fitted in slip")


# ---------------- C1: 2 nights, video, 1-2 Hz GPS with outages ----------------

def test_c1_cycles(c1):
    check_all_valid(c1)                        # 23 of 23
    check_times(c1, 0.010)                     # 2.5 ms now; old 14 ms
    check_distance(c1, 0.06)                   # 0.031 m now
    check_cof_half(c1, 0.01)                   # 0.0056 now
    check_normal_force(c1, 0.005)              # 0.11 % now; old 0.62 % (001200, 2500 N)


def test_c1_positions(c1):
    # with a fix (DGPS or GPS-only): 2.05 m now; in the outage to the end of the arc
    # run: 2.65 m now, 120 m with the old code
    check_positions(c1, 5.0, 6.0)


def test_c1_frames(c1):
    # frames are 11 ms from the cycle edges: with the times within 10 ms the numbers
    # are exact (0 now; old +1)
    check_frames(c1, 0)


def test_c1_tsv(c1):
    check_tsv(c1, 200)                         # contract minimum; 781 rows now


def test_c1_clips(c1):
    check_clips(c1)                            # exact frame lists now


def test_c1_kml(c1):
    check_kml(c1, 5.0)                         # 0.000 m now
