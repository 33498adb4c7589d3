"""The faster campaign stage gives the same outputs (issue 13, the serial part).

Each shortcut against the plain computation it replaces, on data made to hit its
corners: the KML text builder against the ElementTree build (hostile texts and
attributes, empty elements and texts, per-mode texts); the file hash with a
reused buffer against ``hashlib``; the batched atomic writes and curve TSVs against one
file at a time; the background hashing of the run keys (a run is handed out only once
its inputs are hashed; the same keys); the truncated ``exp`` of the Botev fixed point;
the predictions map layer without per-row ``.loc``; the folder listing behind the path
columns of the classifier.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import os
import stat
import threading
import time

import numpy as np
import pandas as pd
import pytest

from trispec import atomic, manifest
from trispec.pipeline import kde
from trispec.reports import classifier as classifier_mod
from trispec.reports import curves, kmz
from trispec.pipeline.stats import valid_mask
from trispec.reports.predictions import DETECTION_STYLES, predictions_kml_folder

HOSTILE = ["a & b", "<tag>", "x > y", 'q"uote', "it's", "\r\n\tcr", "\u00fc\u00df \u2603",
           "\ud800 lone surrogate", "\x01 control", "]]>", "", " ", "&amp;", "#id"]


# ----------------------------------------------------------------- KML text builder
def _both(build):
    """The documents of ``build(builder)`` from the text builder and the ElementTree."""
    out = []
    for cls in (kmz._TextKml, kmz._EtreeKml):
        b = cls(("kml", "kmz"))
        build(b)
        out.append(b.documents())
    return out


def test_text_builder_writes_elementtrees_bytes_for_every_element_kind():
    def build(b):
        b.open("Document", id='a"b<&>\r\n\tc', name="x")
        for text in HOSTILE:
            b.leaf("name", text)
            b.leaf("Snippet", text, maxLines=text or "1")
            b.leaf("value", None, name=text)
        b.open("Folder")          # a container without children: written " />"
        b.close()
        b.open("Folder", visibility="0")
        b.leaves("SimpleData", "name", [(t or "x", t) for t in HOSTILE])
        b.leaves("SimpleData", "name", [])
        b.variant("href", {"kml": "campaign.kmz/files/a&b.png", "kmz": "files/a&b.png"})
        b.variant("href", {"kml": "same", "kmz": "same"})
        b.variant("description", {"kml": "", "kmz": "<p>x</p>"})   # empty in one mode
        b.open("Folder")
        b.open("Folder")
        b.leaf("deep", "\u00fc")
        b.close()
        b.close()
        b.close()
        b.close()

    text, tree = _both(build)
    assert text == tree
    assert text["kml"] != text["kmz"]


def test_text_builder_refuses_what_elementtree_refuses():
    """A text or attribute that is not a string: the same TypeError (the text builder
    when it is given, ElementTree when it writes).
    """
    for cls in (kmz._TextKml, kmz._EtreeKml):
        for text, attrs in ((5, {}), ("x", {"id": 5}), (None, {"id": 2.5})):
            b = cls(("kml",))
            b.open("Document")
            with pytest.raises(TypeError, match="cannot serialize"):
                b.leaf("name", text, **attrs)
                b.documents()


#: texts a pandas string column can hold (no lone surrogate: the layers carry that one)
HOSTILE_CELLS = [t for t in HOSTILE if "\ud800" not in t]


def _hostile_classifier():
    rows = []
    runs = [("n\u00fcght <1>", "101"), ("n\u00fcght <1>", "2<&>"), ("night&2", "'run\"")]
    for (night, run), k in itertools.product(runs, range(7)):
        rows.append({
            "night": night, "run": run, "seq": k + 1,
            "curve_id": f"{night}/{run}/{k + 1:04d}",
            "friction_class": ("high", "medium", "low")[k % 3],
            "measured_class": ("high", "medium", "low")[(k + 1) % 3],
            "valid": k not in (4, 6), "reject_reason": "" if k not in (4, 6) else "data_gap;x<y",
            "lat": np.nan if k == 5 else 52.0 + 0.001 * k,
            "lon": 4.3 + 0.001 * k,
            "start_utc": f"2008-10-14T22:0{k}:00.000000Z",
            "stop_utc": f"2008-10-14T22:0{k}:05.000000Z",
            "cof_half_slip": [0.1, np.nan, 0.25, np.inf, 0.05, 0.3, 0.2][k],
            "train_speed_kmh": 80.0 + k, "track": HOSTILE_CELLS[k],
            "direction": HOSTILE_CELLS[k + 3],
            "frame1_start": None if k == 2 else 10 * k, "fit_a": 0.1 + k,
            "tsv_path": f"{night}/{run}/curves/{k + 1:04d}.tsv",
            "picture_path": f"{night}/{run}/curves/{k + 1:04d}.png" if k % 2 else "",
            "clip_path": f"{night}/{run}/clips/{k + 1:04d}.avi" if k == 3 else ""})
    return pd.DataFrame(rows)


def _tracks():
    t = np.arange(0, 400) * 500_000_000 + pd.Timestamp("2008-10-14T22:00:00Z").value
    return {("n\u00fcght <1>", "101"): {"utc_ns": t, "lat": 52 + 1e-5 * np.arange(400),
                                        "lon": 4.3 + 1e-5 * np.arange(400)},
            ("other night", "9"): {"utc_ns": t[:3], "lat": np.full(3, 52.0),
                                   "lon": np.full(3, 4.0)}}


def _layers():
    pts = tuple(kmz.KmlPoint(name=t or "p", lon=4.3, lat=52.0, description=t, snippet=t,
                             when=t or None, data=(("curve", t), (t or "k", "v")))
                for t in HOSTILE)
    lines = (kmz.KmlLine(name="l<&>", lon=(4.3, 4.4), lat=(52.0, 52.1), description="d&",
                         begin="2008", end=None),
             kmz.KmlLine(name="m", lon=(), lat=(), width=2.5))
    return (kmz.KmlLayer("layer <1> & 'x'", points=pts, lines=lines, description="<b>d</b>",
                         visible=False),
            kmz.KmlLayer("empty"))


@pytest.mark.parametrize("part", ["curves", "layers"])
@pytest.mark.parametrize("modes", [("kml", "kmz"), ("kml",), ("kmz",)])
def test_kml_documents_equal_the_elementtree_build(modes, part):
    df = _hostile_classifier()
    packed = frozenset({df.curve_id[1], df.curve_id[9]})
    kw = dict(modes=modes, limits=(0.1, 0.2), extra_layers=_layers(), kmz_name="c&mp.kmz",
              part=part, layers_name="l&yers.kml")
    for data, tracks in ((df, _tracks()), (df.iloc[:0], None), (df.iloc[:0], _tracks()),
                         (df.drop(columns=["track", "direction", "clip_path"]), None)):
        got = kmz.build_kml_documents(data, tracks, packed, **kw)
        ref = kmz._build(kmz._EtreeKml(modes), data, tracks, packed, **kw)
        assert got == ref


def test_kml_selections_on_few_columns_keep_the_rows():
    """The run folders are filled from the narrow frame: the same placemarks and counts
    as from every column (a column named like a helper one does not leak in).
    """
    df = _hostile_classifier()
    df["_extra"] = "x"
    counts = {}
    for part in ("curves", "layers"):
        got = kmz.build_kml_documents(df, _tracks(), modes=("kml",), part=part)["kml"]
        assert got == kmz._build(kmz._EtreeKml(("kml",)), df, _tracks(), frozenset(),
                                 modes=("kml",), limits=(kmz.LOW_LIMIT, kmz.HIGH_LIMIT),
                                 extra_layers=(), kmz_name="campaign.kmz", part=part)["kml"]
        counts[part] = got.count(b"<Placemark")
    located = pd.to_numeric(df["lat"], errors="coerce").notna()
    # the main document: a Placemark per valid located curve and nothing else
    assert counts["curves"] == int((valid_mask(df) & located).sum())
    # both: located curves (valid and rejected), track, segments
    assert counts["curves"] + counts["layers"] == 3 * 6 + 1 + 5


# ----------------------------------------------------------------- JSON of the records
def _hostile_doc():
    return {
        "floats": [0.0, -0.0, 1.5, -2.25e-300, 1e300, math.nan, math.inf, -math.inf, 0.1],
        "np": [np.float64(0.1), np.float32(0.1), np.float64(np.nan), np.int64(-3),
               np.uint8(255), np.bool_(True), np.bool_(False), np.float16(1.5)],
        "arrays": {"f": np.array([0.5, np.nan, -np.inf, 1e-320]), "i": np.arange(-3, 3),
                   "u": np.array([1, 2], np.uint64), "b": np.array([True, False]),
                   "f32": np.array([0.1, 3.4e38], np.float32), "empty": np.zeros(0),
                   "two_d": np.arange(6.0).reshape(2, 3), "zero_d": np.array(2.5),
                   "obj": np.array(["a", None, 1.5], dtype=object),
                   "s": np.array(["x", "\u00fc"])},
        "texts": HOSTILE + ["\x00", "\\", "/", "\u2028"],
        "ints": [0, -1, 2 ** 70, True, False, None],
        "nested": {"a": [], "b": {}, "c": [[], [{}], [[1]]], "t": (1, (2, [3]))},
        "keys": {"b": 1, "a": 2, "\u00e4": 3, "": 4, "A": 5, "10": 6, "9": 7},
        "rows": [{"x": i * 0.1, "s": f"r{i}", "n": i, "v": i % 2 == 0, "z": None}
                 for i in range(5)],
    }


def test_file_hash_with_a_reused_buffer_equals_hashlib(tmp_path):
    rng = np.random.default_rng(2)
    block = manifest._HASH_BLOCK
    for n in (0, 1, 4095, block - 1, block, block + 1, 2 * block + 7):
        p = tmp_path / f"f{n}"
        p.write_bytes(rng.integers(0, 256, n, dtype=np.uint8).tobytes())
        assert manifest.file_sha256(p) == hashlib.sha256(p.read_bytes()).hexdigest()


def test_atomic_writes_many_and_one(tmp_path):
    items = [(tmp_path / "a" / "b" / f"{i}.tsv", bytes([i]) * (i * 1000)) for i in range(5)]
    items.append((tmp_path / "top.txt", b""))
    atomic.atomic_write_many(items)
    for p, data in items:
        assert p.read_bytes() == data
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(items[0][0].stat().st_mode) == 0o666 & ~umask
    atomic.atomic_write_bytes(items[0][0], b"new")      # replaces
    assert items[0][0].read_bytes() == b"new"
    assert sorted(q.name for q in (tmp_path / "a" / "b").iterdir()) == [f"{i}.tsv"
                                                                        for i in range(5)]
    # a failing write leaves the earlier files, no temporary, nothing under the name
    (tmp_path / "blocker").write_text("a file, not a folder")
    with pytest.raises(OSError):
        atomic.atomic_write_many([(tmp_path / "ok.txt", b"1"),
                                  (tmp_path / "blocker" / "x.txt", b"2")])
    assert (tmp_path / "ok.txt").read_bytes() == b"1"
    assert not [q for q in tmp_path.rglob(".*.tmp")]


def test_atomic_write_failing_mid_write_leaves_no_temporary(tmp_path, monkeypatch):
    p = tmp_path / "x.txt"
    atomic.atomic_write_text(p, "old")

    def broken(fd, data):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "write", broken)
    with pytest.raises(OSError, match="No space"):
        atomic.atomic_write_text(p, "new")
    monkeypatch.undo()
    assert p.read_text() == "old"
    assert [q.name for q in tmp_path.iterdir()] == ["x.txt"]


def test_curve_tsv_bytes_equal_the_text():
    from test_curve_tsv import _curves, pandas_reference

    rng = np.random.default_rng(13)
    for slip, cof in _curves(rng):
        want = curves.curve_tsv_text(slip, cof).encode()
        assert curves.curve_tsv_bytes(slip, cof) == want == pandas_reference(slip, cof).encode()
    with np.errstate(over="ignore"):
        x = 10.0 ** rng.uniform(-320, 308, 20_000) * rng.choice([-1, 1], 20_000)
        assert curves.curve_tsv_bytes(x, x[::-1]) == curves.curve_tsv_text(x, x[::-1]).encode()


def test_curve_tsvs_of_a_run_equal_one_file_at_a_time(tmp_path):
    rng = np.random.default_rng(5)
    cases = [(np.linspace(-12, 12, 1200) + rng.normal(0, 0.01, 1200),
              0.1 + rng.normal(0, 0.02, 1200)),
             (np.array([np.nan, 1.0, -0.0, 12.3455]), np.array([0.1, np.nan, 5e-5, -0.0])),
             (np.zeros(0), np.zeros(0))]
    many = [(tmp_path / "many" / f"{i:04d}.tsv", s, c) for i, (s, c) in enumerate(cases)]
    curves.write_curve_tsvs(many)
    for i, (s, c) in enumerate(cases):
        one = tmp_path / "one" / f"{i:04d}.tsv"
        curves.write_curve_tsv(one, s, c)
        assert (tmp_path / "many" / f"{i:04d}.tsv").read_bytes() == one.read_bytes()


# ----------------------------------------------------------------- run keys in the background
def _specs(tmp_path, n=3):
    from trispec.ingest.campaign import RunSpec

    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "calibration.toml").write_text("")
    specs = []
    for k in range(n):
        run = tmp_path / "c" / "n" / f"r{k}"
        run.mkdir(parents=True)
        (run / "adcs.log").write_bytes(os.urandom(1000 * (k + 1)))
        (run / "1.log").write_text(f"log {k}\n")
        specs.append(RunSpec("n", f"r{k}", run, run.parent))
    return specs, tmp_path / "c" / "calibration.toml"


def test_background_keys_equal_the_keys_at_once_and_come_first(tmp_path, monkeypatch):
    from trispec import process
    from trispec.pipeline.config import Config

    specs, calib = _specs(tmp_path)
    cfg, outputs = Config(), {"skip": []}
    real = manifest.run_key
    done = []

    def slow_key(spec, *a, **kw):
        time.sleep(0.05)
        out = real(spec, *a, **kw)
        done.append(spec.run_id)
        return out

    monkeypatch.setattr(manifest, "run_key", slow_key)
    keys = process._RunKeys(calib, cfg, outputs)
    for s in specs:
        keys.later(s, None)
    tasks = process._HashedFirst([(s, calib, cfg) for s in specs], keys)
    assert len(tasks) == len(specs)
    for t in tasks:     # a run is handed out only once its inputs are hashed
        assert t[0].run_id in done
        assert threading.current_thread() is threading.main_thread()
    got = {s.run_id: keys.get(s.run_id) for s in specs}
    keys.close()
    monkeypatch.undo()
    for s in specs:
        key, hashes = real(s, calib, cfg, None, outputs)
        assert got[s.run_id][0] == key
        assert {k: v["sha256"] for k, v in got[s.run_id][1].items()} == \
            {k: v["sha256"] for k, v in hashes.items()}
    at_once = process._RunKeys(calib, cfg, outputs, background=False)
    at_once.later(specs[0], None)      # without the thread (a forked pool): at once
    assert specs[0].run_id in at_once._done
    assert at_once.get(specs[0].run_id)[0] == got[specs[0].run_id][0]
    at_once.close()


def test_closing_the_keys_stops_hashing_at_the_next_block(tmp_path):
    import threading

    specs, calib = _specs(tmp_path, n=1)
    stop = threading.Event()
    path = specs[0].path / "adcs.log"
    assert manifest.file_sha256(path, stop) == hashlib.sha256(path.read_bytes()).hexdigest()
    stop.set()
    with pytest.raises(manifest.HashingStopped):
        manifest.file_sha256(path, stop)
    with pytest.raises(manifest.HashingStopped):     # not an "unreadable" entry
        manifest.input_hashes(specs[0], calib, None, stop)


def test_file_hash_reads_large_blocks_when_the_size_is_said_to_be_zero(tmp_path, monkeypatch):
    # a file growing while it is hashed, or a file system saying st_size 0: the buffer
    # is never sized down to a byte per read
    path = tmp_path / "f.bin"
    path.write_bytes(os.urandom(3 * manifest._MIN_HASH_BLOCK + 17))
    real_fstat, reads = os.fstat, []

    class Zero:
        def __init__(self, st):
            self.st_size = 0

    monkeypatch.setattr(manifest.os, "fstat", lambda fd: Zero(real_fstat(fd)))
    real_open = open

    class Counting:
        def __init__(self, fh):
            self.fh = fh

        def readinto(self, b):
            reads.append(len(b))
            return self.fh.readinto(b)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def fileno(self):
            return self.fh.fileno()

    monkeypatch.setattr(manifest, "open", lambda *a, **k: Counting(real_open(*a, **k)),
                        raising=False)
    assert manifest.file_sha256(path) == hashlib.sha256(path.read_bytes()).hexdigest()
    assert min(reads) >= manifest._MIN_HASH_BLOCK and len(reads) <= 5


# ----------------------------------------------------------------- KDE fixed point
def _fixed_point_plain(t, N, isq, a2):
    """kde.m's fixed point as first written: every ``exp`` on the whole grid."""
    ell = 7
    f = 2.0 * math.pi ** (2 * ell) * np.sum(isq ** ell * a2 * np.exp(-isq * math.pi ** 2 * t))
    for s in range(ell - 1, 1, -1):
        k0 = math.prod(range(1, 2 * s, 2)) / math.sqrt(2 * math.pi)
        const = (1 + 0.5 ** (s + 0.5)) / 3.0
        time_ = (2 * const * k0 / N / f) ** (2.0 / (3 + 2 * s))
        f = 2.0 * math.pi ** (2 * s) * np.sum(isq ** s * a2 * np.exp(-isq * math.pi ** 2 * time_))
    return t - (2 * N * math.sqrt(math.pi) * f) ** (-2.0 / 5)


def test_fixed_point_with_the_underflowing_tail_left_out_changes_no_bit():
    rng = np.random.default_rng(8)
    for _ in range(60):
        n = int(rng.choice([2 ** 6, 2 ** 10, 2 ** 12, 2 ** 14]))
        isq = np.arange(1, n, dtype=float) ** 2
        a2 = rng.random(n - 1) ** rng.uniform(1, 8) * 10.0 ** rng.uniform(-12, 0)
        N = int(rng.integers(3, 5000))
        tables = kde._fixed_point_tables(isq, a2)
        for t in (0.0, 1e-12, 1e-7, 1e-5, 3e-4, 0.01, 0.1, float(rng.uniform(0, 0.1))):
            with np.errstate(all="ignore"):
                want = _fixed_point_plain(t, N, isq, a2)
                got = kde._fixed_point(t, N, isq, a2, tables)
            assert got == want or (math.isnan(got) and math.isnan(want))


def test_exp_of_the_head_equals_exp_of_everything():
    pos = np.arange(1, 2 ** 12, dtype=float) ** 2 * math.pi ** 2
    for time_ in (1e-300, 1e-9, 745.0 / pos[100], 760.0 / pos[100], 1e-3, 1.0, 1e300):
        assert np.array_equal(kde._exp_scaled(-pos, pos, time_), np.exp(-pos * time_))
    for time_ in (0.0, -1e-3, math.nan, math.inf, np.float64(2e-4)):
        with np.errstate(all="ignore"):
            assert np.array_equal(kde._exp_scaled(-pos, pos, time_), np.exp(-pos * time_),
                                  equal_nan=True)


# ----------------------------------------------------------------- predictions map layer
def _folder_plain(table, classifier):
    """predictions_kml_folder as first written (``val.loc`` and ``.iloc`` per curve)."""
    from trispec.pipeline.stats import valid_mask

    det = table[(table["section"] == "detection") & (table["quantity"] == "threshold")]
    if det.empty or not np.isfinite(float(det["value"].iloc[0])):
        return []
    thr = float(det["value"].iloc[0])
    cur = table[(table["section"] == "curve") & (table["scope"] == "curve")]
    val = cur.pivot_table(index=["id", "source"], columns="quantity", values="value",
                          aggfunc="first")
    df = classifier
    ok = np.array(valid_mask(df), bool) if "valid" in df else np.ones(len(df), bool)
    lat = pd.to_numeric(df.get("lat"), errors="coerce").to_numpy(float)
    lon = pd.to_numeric(df.get("lon"), errors="coerce").to_numpy(float)
    ok &= np.isfinite(lat) & np.isfinite(lon)
    out = []
    for i in np.nonzero(ok)[0]:
        cid = str(df["curve_id"].iloc[i])
        if (cid, "measured_fit") not in val.index:
            continue
        m = val.loc[(cid, "measured_fit")]
        f1 = float(m["f_at_1_pct"])
        called = f1 < thr
        is_low = str(df["friction_class"].iloc[i]) == "low"
        style = (("true_low" if is_low else "false_low") if called
                 else ("missed_low" if is_low else "true_not_low"))
        lines = [f"class {df['friction_class'].iloc[i]}; detector (COF at 1 % < {thr:.4f}): "
                 + ("low" if called else "not low"),
                 f"COF at 1 / 5 / 15 %: {f1:.3f} / {float(m['f_at_5_pct']):.3f} / "
                 f"{float(m['f_at_15_pct']):.3f}",
                 f"braking gain of WSP at 5 % instead of 15 %: "
                 f"{100 * float(m['gain_5_vs_15']):+.0f} %"]
        if (cid, "full_size") in val.index:
            fs = val.loc[(cid, "full_size")]
            lines.append(f"full-size wheel: f_max {float(fs['f_max']):.3f} at "
                         f"{float(fs['slip_at_f_max_pct']):.2f} %, f at 15 % "
                         f"{float(fs['f_at_15_pct']):.3f}")
        out.append((cid, float(lon[i]), float(lat[i]), "\n".join(lines), style))
    return out


def _predictions_case():
    ids = [f"n/r/{i:04d}" for i in range(8)]
    rows = [{"section": "detection", "scope": "campaign", "id": "", "source": "",
             "quantity": "threshold", "value": 0.08}]
    q = ("f_at_1_pct", "f_at_5_pct", "f_at_15_pct", "gain_5_vs_15", "f_max",
         "slip_at_f_max_pct")
    for i, cid in enumerate(ids):
        if i == 2:
            continue                              # no measured fit
        for k, name in enumerate(q):
            v = 0.05 + 0.01 * i + 0.001 * k if not (i == 4 and k == 1) else np.nan
            rows.append({"section": "curve", "scope": "curve", "id": cid,
                         "source": "measured_fit", "quantity": name, "value": v})
        if i % 3 == 0:
            for name in ("f_max", "slip_at_f_max_pct", "f_at_15_pct"):
                rows.append({"section": "curve", "scope": "curve", "id": cid,
                             "source": "full_size", "quantity": name, "value": 0.3 + i})
    rows.append({"section": "curve", "scope": "curve", "id": ids[1], "source": "measured_fit",
                 "quantity": "f_at_1_pct", "value": 9.0})   # a duplicate: 'first' keeps 1st
    table = pd.DataFrame(rows)
    clf = pd.DataFrame({"curve_id": ids, "valid": [True] * 7 + [False],
                        "friction_class": ["low", "high", "low", "medium", np.nan, "low",
                                           "high", "low"],
                        "lat": [52.0, 52.1, 52.2, np.nan, 52.4, 52.5, 52.6, 52.7],
                        "lon": [4.0] * 8})
    return table, clf


def test_predictions_folder_equals_the_per_row_lookup():
    table, clf = _predictions_case()
    got = predictions_kml_folder(table, clf)
    assert got == _folder_plain(table, clf)
    assert {m[4] for m in got} <= set(DETECTION_STYLES) and len(got) == 5
    no_class = clf.drop(columns=["friction_class"]).assign(lat=np.nan)
    assert predictions_kml_folder(table, no_class) == []      # nothing located: no lookup


# ----------------------------------------------------------------- path columns
def test_folder_listing_equals_is_file(tmp_path):
    out = tmp_path / "out"
    cur = out / "n" / "r1" / "curves"
    cur.mkdir(parents=True)
    (cur / "0001.png").write_bytes(b"x")
    (cur / "0002.tsv").write_bytes(b"x")
    (cur / "0003.png").mkdir()                          # a folder named like a file
    os.symlink(cur / "0001.png", cur / "0004.png")      # a link to a file
    os.symlink(cur / "missing", cur / "0005.png")       # a dangling link
    (out / "n" / "r1" / "clips").mkdir()
    (out / "n" / "r1" / "clips" / "0001.mp4").write_bytes(b"x")
    (out / "n" / "r2").write_text("a file where a run folder would be")
    look = classifier_mod._FileLookup(out)
    rels = [f"n/{r}/{d}/{s:04d}.{e}" for r in ("r1", "r2", "r3") for d in ("curves", "clips")
            for s in range(1, 7) for e in ("png", "tsv", "avi", "mp4")]
    rels += ["n/r1/curves/../curves/0001.png", "n/r1/./curves/0001.png", "n/r1/curves/"]
    for rel in rels:
        assert look(rel) == (out / rel).is_file(), rel
    df = pd.DataFrame({"night": ["n"] * 6, "run": ["r1"] * 5 + ["r2"],
                       "seq": [1, 2, 3, 4, None, 1]})
    got = classifier_mod.with_output_paths(df, out)
    assert list(got["picture_path"]) == ["n/r1/curves/0001.png", "", "", "n/r1/curves/0004.png",
                                         "", ""]
    assert list(got["tsv_path"]) == ["", "n/r1/curves/0002.tsv", "", "", "", ""]
    assert list(got["clip_path"]) == ["n/r1/clips/0001.mp4", "", "", "", "", ""]
