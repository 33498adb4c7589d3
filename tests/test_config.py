"""One nested Config: every setting reachable from --config and recorded in provenance."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from trispec.pipeline.config import ClassLimits, Config
from trispec.pipeline.fit import FitConfig
from trispec.pipeline.stats import classify_cof, is_true, valid_mask


def test_sections_from_toml(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('stamp_window_s = 0\n[fit]\nmin_points = 30\n[representative]\n'
                 'min_curves = 12\nmode_features = ["cof_max", "initial_slope"]\n'
                 '[classes]\nlow = 0.06\nhigh = 0.16\n[rheology]\nmodel = "maxwell"\n')
    cfg = Config.from_toml(p)
    assert cfg.fit == FitConfig(min_points=30)
    assert cfg.representative.min_curves == 12
    assert cfg.representative.mode_features == ("cof_max", "initial_slope")
    assert cfg.classes == ClassLimits(0.06, 0.16)
    assert cfg.rheology.model == "maxwell"
    d = cfg.as_dict()
    assert d["fit"]["min_points"] == 30 and d["classes"]["high"] == 0.16


@pytest.mark.parametrize("text, match", [
    ("fs_hz = 0\n", "fs_hz"),
    ("[fit]\nmin_pointz = 3\n", r"unknown keys \['min_pointz'\] in \[fit\]"),
    ("[classes]\nlow = 0.2\nhigh = 0.1\n", "0 < low < high"),
    ("fit = 3\n", r"\[fit\] must be a table"),
    ("[rheology]\nmodel = 'newton'\n", "Allowed values are 'auto'"),
    ("colour = 'red'\n", "unknown configuration keys"),
])
def test_bad_config_names_file_and_key(tmp_path, text, match):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ValueError, match=match) as exc:
        Config.from_toml(p)
    assert "bad.toml" in str(exc.value)


def test_class_limits_are_applied_in_one_place():
    c = np.array([0.05, 0.07, 0.1, 0.15, 0.151, np.nan])
    assert list(classify_cof(c)) == ["low", "medium", "medium", "medium", "high", ""]
    assert list(classify_cof(c, 0.06, 0.1)) == ["low", "medium", "medium", "high", "high", ""]


def test_one_reading_of_valid():
    # the string "false" is not valid (astype(bool) would read it as True)
    cells = [True, False, "true", "false", "TRUE", " True ", "", "1", "0", 1, 0, None,
             np.nan, np.True_, np.False_]
    want = [True, False, True, False, True, True, False, True, False, True, False, False,
            False, True, False]
    assert [is_true(c) for c in cells] == want
    df = pd.DataFrame({"valid": pd.Series(cells, dtype=object)})
    assert list(valid_mask(df)) == want


def test_kml_reads_text_false_as_invalid(tmp_path):
    from trispec.reports.kml import write_kml

    df = pd.DataFrame({"curve_id": ["n/r/0001", "n/r/0002"], "night": ["n", "n"],
                       "run": ["r", "r"], "valid": ["false", "true"], "lat": [51.9, 51.91],
                       "lon": [4.5, 4.51], "friction_class": ["low", "high"],
                       "cof_half_slip": [0.05, 0.2], "start_utc": ["2008-10-14T23:00:00Z"] * 2,
                       "reject_reason": ["wheel_lifted", ""], "seq": [1, 2],
                       "slip_max_pct": [14.0, 14.0], "train_speed_kmh": [80.0, 80.0],
                       "distance_m": [133.0, 133.0], "duration_s": [6.0, 6.0]})
    write_kml(tmp_path / "c.kml", df)
    import xml.etree.ElementTree as ET

    ns = "{http://www.opengis.net/kml/2.2}"
    folder = {}
    # the rejected cycles are in the layers document beside the KML
    for f in ("c.kml", "c_layers.kml"):
        for d in ET.parse(tmp_path / f).getroot().iter(f"{ns}Document"):
            for pm in d.findall(f"{ns}Placemark"):
                cid = next(s.text for s in pm.iter(f"{ns}SimpleData")
                           if s.get("name") == "curve_id")
                folder[cid] = d.findtext(f"{ns}name")
    # "false" as text is invalid: n/r/0001 only in the hidden rejected folder
    assert folder == {"n/r/0001": "rejected - n/r", "n/r/0002": "high - n/r"}


def test_file_errors_share_one_base(tmp_path):
    from trispec.ingest.calibration import CalibrationError, load_calibration
    from trispec.ingest.curves import CurveFileError, read_curve_tsv
    from trispec.ingest.errors import FileProblem
    from trispec.ingest.readers import LogError, read_log

    bad = tmp_path / "c.tsv"
    bad.write_text("slip\tcof\n1\t0.1\n")
    with pytest.raises(CurveFileError) as exc:
        read_curve_tsv(bad)
    assert isinstance(exc.value, FileProblem) and exc.value.line == 1
    assert str(exc.value).startswith(f"{bad}, line 1: the header")
    cal = tmp_path / "calibration.toml"
    cal.write_text("[force]\nfx_newton_per_volt = \n")
    with pytest.raises(CalibrationError) as exc:
        load_calibration(cal)
    assert isinstance(exc.value, FileProblem) and exc.value.path == cal
    with pytest.raises(LogError) as exc:
        read_log(tmp_path / "adcs.log", "adcs")
    assert isinstance(exc.value, FileProblem)
