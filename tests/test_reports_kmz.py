"""campaign.kmz read back by the readers a user's tool would use.

* GDAL's LIBKML driver through pyogrio (what QGIS uses),
* fastkml, and its bundled OGC KML 2.2 XML schema for validation.
"""

from __future__ import annotations

import struct
import zipfile

import cv2
import numpy as np
import pandas as pd
import pytest
from reports_helpers import sample_output, simulated

fastkml = pytest.importorskip("fastkml")
pyogrio = pytest.importorskip("pyogrio")


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    return simulated(tmp_path_factory)


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    return sample_output(tmp_path_factory)


def _valid(df):
    v = df["valid"].astype(str).str.lower() == "true"
    return df[v & df["lat"].notna()].set_index("curve_id")


def _placemarks(kmz_path, member="doc.kml"):
    """(folder path, placemark) of every Placemark of a document of the KMZ, via fastkml."""
    from fastkml import kml

    data = zipfile.ZipFile(kmz_path).read(member)
    doc = kml.KML.from_string(data).features[0]

    def walk(f, path):
        for x in getattr(f, "features", None) or []:
            if type(x).__name__ == "Placemark":
                yield path, x
            else:
                yield from walk(x, path + ((x.name, x.visibility),))

    return list(walk(doc, ()))


def _data(pm):
    """The typed fields (SchemaData) of a placemark, read from its XML."""
    import xml.etree.ElementTree as ET

    el = ET.fromstring(pm.to_string())
    ns = "{http://www.opengis.net/kml/2.2}"
    return {d.get("name"): d.text for d in el.iter(f"{ns}SimpleData")}


def _wkb_point(wkb):
    order = "<" if wkb[0] == 1 else ">"
    (gtype,) = struct.unpack(order + "I", wkb[1:5])
    assert gtype & 0xFF == 1, "not a point"
    x, y = struct.unpack(order + "dd", wkb[5:21])
    return x, y


@pytest.mark.parametrize("which", ["sim", "sample"])
def test_schema_valid(which, sim, sample, tmp_path):
    from fastkml.validator import validate

    out = sim[3] if which == "sim" else sample[2]
    for member in ("doc.kml", "layers.kml"):
        doc = tmp_path / member
        doc.write_bytes(zipfile.ZipFile(out / "campaign.kmz").read(member))
        assert validate(file_to_validate=str(doc)) is True
    for name in ("campaign.kml", "campaign_layers.kml"):
        assert validate(file_to_validate=str(out / name)) is True
    assert zipfile.ZipFile(out / "campaign.kmz").namelist()[0] == "doc.kml"


@pytest.mark.parametrize("which", ["sim", "sample"])
def test_main_document_has_one_placemark_per_valid_curve_and_links_the_layers(
        which, sim, sample):
    """Output contract B: one Placemark per valid curve at its start position; the
    tracks, the rejected cycles and the predictions are in the linked layers document,
    which both files reach (the KML the file beside it, the KMZ its own member).
    """
    import xml.etree.ElementTree as ET

    df, out = (sim[2], sim[3]) if which == "sim" else (sample[1], sample[2])
    valid = _valid(df)
    kmz = zipfile.ZipFile(out / "campaign.kmz")
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    for name, data, target in (
            ("kml", (out / "campaign.kml").read_bytes(), "campaign_layers.kml"),
            ("kmz", kmz.read("doc.kml"), "layers.kml")):
        root = ET.fromstring(data)
        marks = root.findall(".//k:Placemark", ns)
        assert len(marks) == len(valid), name
        ids = sorted(m.find(".//k:SimpleData[@name='curve_id']", ns).text for m in marks)
        assert ids == sorted(valid.index), name
        for m in marks:
            cid = m.find(".//k:SimpleData[@name='curve_id']", ns).text
            lon, lat = map(float, m.find("k:Point/k:coordinates", ns).text.split(",")[:2])
            assert lat == pytest.approx(valid.loc[cid, "lat"], abs=1e-6)
            assert lon == pytest.approx(valid.loc[cid, "lon"], abs=1e-6)
        hrefs = [h.text for h in root.findall(".//k:NetworkLink/k:Link/k:href", ns)]
        assert hrefs == [target], name
    assert (out / "campaign_layers.kml").is_file()
    assert "layers.kml" in kmz.namelist()
    layers = ET.fromstring(kmz.read("layers.kml"))
    names = [n.text for n in layers.iter("{http://www.opengis.net/kml/2.2}name")]
    assert any(n and n.startswith("track - ") for n in names)


def test_no_layers_no_link_and_no_stale_layers_file(tmp_path):
    """A campaign without tracks, rejected cycles or extra layers: no NetworkLink, no
    layers file (and one of an earlier invocation is removed).
    """
    from trispec.reports.kmz import write_kml_and_kmz

    df = pd.DataFrame({"curve_id": ["n/r/0001"], "night": ["n"], "run": ["r"], "seq": [1],
                       "valid": [True], "friction_class": ["high"], "reject_reason": [""],
                       "lat": [51.9], "lon": [4.4], "start_utc": ["2008-10-14T22:00:00Z"],
                       "stop_utc": ["2008-10-14T22:00:06Z"], "cof_half_slip": [0.25]})
    (tmp_path / "campaign_layers.kml").write_text("stale")
    write_kml_and_kmz(tmp_path / "campaign.kml", tmp_path / "campaign.kmz", df,
                      out_dir=tmp_path)
    assert b"NetworkLink" not in (tmp_path / "campaign.kml").read_bytes()
    assert not (tmp_path / "campaign_layers.kml").exists()
    assert zipfile.ZipFile(tmp_path / "campaign.kmz").namelist()[0] == "doc.kml"
    assert "layers.kml" not in zipfile.ZipFile(tmp_path / "campaign.kmz").namelist()


def test_gdal_reads_one_point_per_valid_curve(sim):
    import pyogrio.raw as raw

    _, _, df, out = sim
    valid = _valid(df)
    kmz = out / "campaign.kmz"
    seen = {}
    for layer, _ in pyogrio.list_layers(kmz):
        meta, _, geom, fields = raw.read(kmz, layer=layer)
        names = list(meta["fields"])
        if "curve_id" not in names:  # another stage's layer (the predictions)
            continue
        for i, wkb in enumerate(geom):
            if wkb is None or struct.unpack("<I" if wkb[0] == 1 else ">I", wkb[1:5])[0] & 0xFF != 1:
                continue
            cid = fields[names.index("curve_id")][i]
            seen[cid] = (_wkb_point(wkb), layer, fields[names.index("friction_class")][i])
    assert sorted(seen) == sorted(valid.index)
    for cid, ((lon, lat), layer, cls) in seen.items():
        assert lat == pytest.approx(valid.loc[cid, "lat"], abs=1e-6)
        assert lon == pytest.approx(valid.loc[cid, "lon"], abs=1e-6)
        assert cls == valid.loc[cid, "friction_class"]
        # one uniquely named layer per class container (not "high (#2)")
        night, run = cid.split("/")[:2]
        assert layer == f"{cls} - {night}/{run}"


def test_folders_timestamps_styles_and_pictures(sim):
    _, _, df, out = sim
    valid = _valid(df)
    kmz = zipfile.ZipFile(out / "campaign.kmz")
    points = [(p, pm) for p, pm in _placemarks(out / "campaign.kmz")
              if type(pm.geometry).__name__ == "Point"]
    assert len(points) == len(valid)
    for path, pm in points:
        cid = _data(pm)["curve_id"]
        row = valid.loc[cid]
        assert pm.name == str(int(row["seq"]))  # short label
        assert [n for n, _ in path] == [row["night"], str(row["run"]),
                                        f"{row['friction_class']} - {row['night']}/{row['run']}"]
        assert pm.times.timestamp.dt == pd.Timestamp(row["start_utc"]).to_pydatetime()
        assert pm.style_url.url == f"#curve_{row['friction_class']}"
        member = f"files/{row['night']}/{row['run']}/{int(row['seq']):04d}.jpg"
        assert f'src="{member}"' in pm.description
        img = cv2.imdecode(np.frombuffer(kmz.read(member), np.uint8), cv2.IMREAD_COLOR)
        assert img is not None and img.shape[1] == 640
        assert f"{row['cof_half_slip']:.3f}" in pm.description


def test_track_lines_coloured_by_class(sim):
    _, result, df, out = sim
    valid = _valid(df)
    lines = [(p, pm) for p, pm in _placemarks(out / "campaign.kmz", "layers.kml")
             if type(pm.geometry).__name__ == "LineString"]
    per_curve = {pm.snippet.text if hasattr(pm.snippet, "text") else str(pm.snippet): pm
                 for p, pm in lines if pm.name != "measured track"}
    assert sorted(per_curve) == sorted(valid.index)
    for cid, pm in per_curve.items():
        assert pm.style_url.url == f"#curve_{valid.loc[cid, 'friction_class']}"
        lon0, lat0 = pm.geometry.coords[0][:2]
        # the coloured stretch starts at the fix before the curve start: the track keeps
        # one fix a second, 22 m at 80 km/h
        dy = (lat0 - valid.loc[cid, "lat"]) * 111_195.0
        dx = (lon0 - valid.loc[cid, "lon"]) * 111_195.0 * np.cos(np.radians(lat0))
        assert np.hypot(dx, dy) < 30.0
        assert pm.times.begin.dt == pd.Timestamp(valid.loc[cid, "start_utc"]).to_pydatetime()
    whole = [pm for p, pm in lines if pm.name == "measured track"]
    assert len(whole) == len(result.runs)


def test_invalid_curves_hidden_with_reasons(sample):
    _, df, out = sample
    inv = df[(df["valid"].astype(str).str.lower() != "true") & df["lat"].notna()]
    assert len(inv) > 0
    marks = {_data(pm)["curve_id"]: (p, pm)
             for p, pm in _placemarks(out / "campaign.kmz", "layers.kml")
             if p and p[-1][0].startswith("rejected - ")}
    assert sorted(marks) == sorted(inv["curve_id"])
    for row in inv.itertuples():
        path, pm = marks[row.curve_id]
        assert path[-1][1] in (False, 0)  # hidden folder
        assert pm.visibility in (False, 0)
        assert row.reject_reason in pm.description


def test_kmz_deterministic(sim, tmp_path):
    from trispec.reports.kmz import write_kmz

    _, result, df, out = sim
    tracks = {(r.night, r.run): r.signals["gps"] for r in result.runs}
    from trispec.reports.classifier import classifier_frame

    from trispec.reports.predictions import predictions_kml_layer

    rows = [row for r in result.runs for row in r.rows]
    layers = (predictions_kml_layer(result.predictions, classifier_frame(rows)),)
    write_kmz(tmp_path / "again.kmz", classifier_frame(rows), tracks, picture_dir=out,
              extra_layers=layers)
    assert (tmp_path / "again.kmz").read_bytes() == (out / "campaign.kmz").read_bytes()
