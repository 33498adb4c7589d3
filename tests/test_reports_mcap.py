"""Per-run MCAP files read back with the mcap reader and checked against the run."""

from __future__ import annotations

import base64
import collections
import json

import cv2
import numpy as np
import pytest
from reports_helpers import run_dir, simulated

from trispec.ingest.readers import read_log
from trispec.ingest.video import index_camera
from trispec.reports.mcap_export import TOPICS, write_run_mcap
from trispec.simulator.video import decode_frame_number

mcap_reader = pytest.importorskip("mcap.reader")


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    return simulated(tmp_path_factory)


def _read(path):
    msgs = collections.defaultdict(list)
    with open(path, "rb") as fh:
        reader = mcap_reader.make_reader(fh)
        summary = reader.get_summary()
        schemas = {}
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            schemas[channel.topic] = (schema.name, schema.encoding, channel.message_encoding)
            msgs[channel.topic].append((message.log_time, json.loads(message.data)))
    return summary, schemas, msgs


def test_topics_counts_and_time_range(sim):
    _, result, df, out = sim
    spec = {(s.night, s.run): s for s in result.campaign.runs}
    for r in result.runs:
        summary, schemas, msgs = _read(run_dir(out, r.night, r.run) / f"{r.run}.mcap")
        assert sorted(msgs) == sorted(TOPICS)
        assert schemas["/gps"] == ("foxglove.LocationFix", "jsonschema", "json")
        assert schemas["/camera1/image"][0] == "foxglove.CompressedImage"
        assert schemas["/trispec/events"][0] == "foxglove.Log"
        sig, gps = r.signals, r.signals["gps"]
        assert len(msgs["/trispec/signals"]) == len(sig["utc_ns"])
        assert len(msgs["/gps"]) == len(gps["utc_ns"])
        assert len(msgs["/trispec/curves"]) == len(msgs["/trispec/events"]) == len(r.rows)
        # camera: every line of 1.log whose segment is readable
        tab = read_log(spec[(r.night, r.run)].path / "1.log", "frames")
        seg, _ = index_camera(spec[(r.night, r.run)].path, 1).locate(
            tab.line - 1 - int(tab.has_header))
        assert len(msgs["/camera1/image"]) == int((seg >= 0).sum()) < len(tab)
        t_all = np.concatenate([sig["utc_ns"], gps["utc_ns"], tab.utc_ns[seg >= 0]])
        assert summary.statistics.message_start_time == t_all.min()
        assert summary.statistics.message_end_time == t_all.max()
        assert summary.statistics.message_count == sum(len(v) for v in msgs.values())
        # log time equals the message's own time stamp, messages in time order
        for lst in msgs.values():
            t = np.array([lt for lt, _ in lst])
            assert np.all(np.diff(t) >= 0)
            stamps = np.array([m["timestamp"]["sec"] * 10**9 + m["timestamp"]["nsec"]
                               for _, m in lst])
            assert np.array_equal(t, stamps)


def test_values_match_signals_classifier_and_video(sim):
    _, result, df, out = sim
    r = result.runs[0]
    _, _, msgs = _read(run_dir(out, r.night, r.run) / f"{r.run}.mcap")
    sig = r.signals
    k = len(sig["utc_ns"]) // 2
    m = msgs["/trispec/signals"][k][1]
    assert m["v_train_kmh"] == pytest.approx(sig["v_train_ms"][k] * 3.6)
    assert m["slip_pct"] == pytest.approx(sig["slip_pct"][k])
    assert m["fz_n"] == pytest.approx(sig["fz_n"][k])
    assert m["wheel_down"] == bool(sig["wheel_down"][k])
    g = msgs["/gps"][3][1]
    assert (g["latitude"], g["longitude"]) == pytest.approx((sig["gps"]["lat"][3],
                                                             sig["gps"]["lon"][3]))
    rows = df[df["run"] == r.run].set_index("curve_id")
    for _, c in msgs["/trispec/curves"]:
        row = rows.loc[c["curve_id"]]
        assert c["start_utc"] == row["start_utc"]
        assert c["cof_half_slip"] == pytest.approx(row["cof_half_slip"], abs=1e-5)  # CSV: 5 d.
        assert (c["lat"], c["lon"]) == pytest.approx((row["lat"], row["lon"]), abs=1e-6)
    for _, e in msgs["/trispec/events"]:
        assert e["level"] == 2 and e["name"] in rows.index
    # a constant coordinate frame; the frame number on /camera1/frame at the same time
    assert {im["frame_id"] for _, im in msgs["/camera1/image"]} == {"camera1"}
    numbers = dict((t, f["frame_number"]) for t, f in msgs["/camera1/frame"])
    assert len(numbers) == len(msgs["/camera1/image"])
    for t, im in msgs["/camera1/image"][::97]:
        img = cv2.imdecode(np.frombuffer(base64.b64decode(im["data"]), np.uint8),
                           cv2.IMREAD_COLOR)
        assert img.shape == (511, 640, 3) and im["format"] == "jpeg"
        assert decode_frame_number(img) == numbers[t]
    # GPS quality: one record per fix, the covariance grows from DGPS to GPS
    q = msgs["/gps/quality"]
    assert len(q) == len(msgs["/gps"])
    codes = np.asarray(sig["gps"]["fix"])
    assert [m["fix"] for _, m in q] == ["DGPS" if c == 2 else "GPS" for c in codes]
    for (_, g), (_, m) in zip(msgs["/gps"], q, strict=True):
        assert g["position_covariance_type"] == 1
        assert g["position_covariance"][0] == pytest.approx(m["horizontal_sigma_m"] ** 2)


def test_mcap_deterministic(sim, tmp_path):
    _, result, _, out = sim
    spec = {(s.night, s.run): s for s in result.campaign.runs}
    r = result.runs[1]
    p = write_run_mcap(tmp_path / "x.mcap", r, spec[(r.night, r.run)].path)
    assert p.read_bytes() == (run_dir(out, r.night, r.run) / f"{r.run}.mcap").read_bytes()


def test_schema_descriptions_and_shipped_layout():
    from pathlib import Path

    from trispec.reports.mcap_export import SCHEMAS, foxglove_layout

    for name, schema in SCHEMAS.items():
        for field, spec in schema["properties"].items():
            if field == "timestamp":
                continue
            if name.startswith("trispec."):  # our own: a real description, not the name
                assert spec.get("description", field) != field, (name, field)
    shipped = Path(__file__).resolve().parents[1] / "docs" / "foxglove-layout.json"
    assert json.loads(shipped.read_text()) == foxglove_layout()
    layout = foxglove_layout()
    text = json.dumps(layout)
    for topic in ("/gps", "/camera1/image", "/trispec/events", "/trispec/curves"):
        assert topic in TOPICS and topic in text

    def leaves(node):
        if isinstance(node, str):
            return [node]
        return leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(layout["configById"])


def test_messages_validate_against_the_official_foxglove_schemas(sim):
    """Every message on a foxglove.* channel is valid under the official Foxglove JSON
    schema of its type (tests/data/foxglove, from github.com/foxglove/schemas)."""
    jsonschema = pytest.importorskip("jsonschema")
    from pathlib import Path

    here = Path(__file__).parent / "data" / "foxglove"
    official = {f"foxglove.{p.stem}": json.loads(p.read_text()) for p in here.glob("*.json")}
    _, result, _, out = sim
    checked = collections.Counter()
    for r in result.runs:
        with open(run_dir(out, r.night, r.run) / f"{r.run}.mcap", "rb") as fh:
            reader = mcap_reader.make_reader(fh)
            for schema, channel, message in reader.iter_messages():
                if schema.name not in official:
                    continue
                # the schema in the file has every official field (LocationFix also a
                # newer optional `color`), and each message obeys the official schema
                assert json.loads(schema.data)["properties"].keys() >= \
                    official[schema.name]["properties"].keys(), schema.name
                jsonschema.validate(json.loads(message.data), official[schema.name])
                checked[schema.name] += 1
    assert {"foxglove.LocationFix", "foxglove.CompressedImage", "foxglove.Log"} <= set(checked)
