"""``trispec-process invert`` takes speed and load from where the curve came from (issue 14.3).

A small simulated campaign (one 90 s run at 60 km/h and 1250 N, a low class generated
from an Eyring rheology) processed end to end; a curve of its output tree inverted by
the CLI without options gives its row of ``rheology.csv``; the same file elsewhere
gets the nominal values, said on stderr.
"""

import json
import shutil

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from trispec.cli.invert import curve_context, invert
from trispec.simulator.rheology_layers import RheologyCurveClass

LOW_LAYER = {
    "model": "eyring",
    "eyring_stress": 12e6,
    "viscosity": 0.6,
    "pressure_viscosity_index": 0.46,
    "temperature_viscosity_index": 1.2,
    "inlet_temperature": 10.0,
}


@pytest.fixture(scope="module")
def campaign_out(tmp_path_factory):
    from trispec.process import process_campaign
    from trispec.simulator import SimConfig, simulate_campaign
    from trispec.simulator.config import CURVE_CLASSES, NightSpec, Realities

    tmp = tmp_path_factory.mktemp("inv")
    classes = dict(CURVE_CLASSES)
    classes["Low rheology"] = RheologyCurveClass(a=0.05, b=0.8, c=5.0, a_sd=0.0, rheology=LOW_LAYER)
    cfg = SimConfig(
        seed=8,
        nights=(
            NightSpec("2008-10-14_hoekselijn", "hoekselijn", runs=1,
                      classes=("Low rheology",), video_runs=()),
        ),
        run_duration_s=60.0,
        realities=Realities.only("vibration_noise", "spikes"),
        video=False,
        curve_classes=classes,
        train_speed_kmh=60.0,
        delta_v_kmh=8.0,
        delta_v_spread_kmh=0.5,
        normal_force_n=1250.0,
    )
    sim = simulate_campaign(tmp / "sim", cfg)
    out = tmp / "out"
    process_campaign(sim.campaign_dir, out, skip=frozenset({"clips", "pictures", "mcap", "report"}))
    return out


def _curve_path(out, curve_id):
    night, run, seq = curve_id.split("/")
    return out / night / run / "curves" / f"{int(seq):04d}.tsv"


def test_invert_in_an_output_tree_gives_the_row_of_rheology_csv(campaign_out):
    out = campaign_out
    rh = pd.read_csv(out / "rheology.csv")
    cl = pd.read_csv(out / "classifier.csv")
    rows = rh[(rh["kind"] == "curve") & (rh["model"] != "none")]
    assert len(rows) >= 2, rh[["curve_id", "model", "message"]]
    for _, row in rows.head(2).iterrows():
        path = _curve_path(out, row["curve_id"])
        ctx = curve_context(path)
        c = cl[cl["curve_id"] == row["curve_id"]].iloc[0]
        assert ctx["speed_kmh"] == pytest.approx(c["train_speed_kmh"])
        assert ctx["normal_load_n"] == pytest.approx(c["normal_force_n"])
        assert ctx["friction_class"] == "low"
        # the simulated run: ~60 km/h and ~1250 N, not the nominal 80 km/h / 1200 N
        assert abs(ctx["speed_kmh"] - 60.0) < 5.0 and abs(ctx["normal_load_n"] - 1200.0) > 10.0
        run = CliRunner().invoke(invert, [str(path)])
        assert run.exit_code == 0, run.output
        assert run.stderr == ""  # nothing assumed
        res = json.loads(run.stdout)
        assert res["inputs"]["sources"]["speed_kmh"].startswith("classifier.csv")
        # classifier.csv holds the speed to 0.01 km/h, the stage had it unrounded
        assert res["inputs"]["speed_kmh"] == pytest.approx(row["speed_kmh"], abs=0.006)
        assert res["inputs"]["normal_load_n"] == pytest.approx(row["normal_load_n"], abs=0.06)
        assert res["model"] == row["model"]
        for p in ("eyring_stress_pa", "pressure_viscosity_index", "temperature_viscosity_index",
                  "f_c", "s_ep_pct", "shear_modulus_pa"):
            if p in res and np.isfinite(row[p]):
                # the same fit; the inputs differ by the rounding of classifier.csv
                assert res[p] == pytest.approx(row[p], rel=1e-3), p
                assert abs(res[p] - row[p]) < 0.05 * row[f"{p}_se"], p
                assert res["status"][p] == row[f"{p}_status"]


def test_invert_elsewhere_says_which_defaults_it_used(campaign_out, tmp_path):
    rh = pd.read_csv(campaign_out / "rheology.csv")
    row = rh[(rh["kind"] == "curve") & (rh["model"] != "none")].iloc[0]
    src = _curve_path(campaign_out, row["curve_id"])
    loose = tmp_path / "0001.tsv"
    shutil.copy(src, loose)
    run = CliRunner().invoke(invert, [str(loose)])
    assert run.exit_code == 0, run.output
    assert "not inside an output tree" in run.stderr
    assert "nominal normal load 1200 N" in run.stderr and "nominal speed 80 km/h" in run.stderr
    res = json.loads(run.stdout)
    assert res["inputs"]["sources"]["normal_load_n"] == "nominal default"
    # the stated values silence the note and give the tree's answer back
    cal = next((campaign_out.parent / "sim").rglob("calibration.toml"))
    run = CliRunner().invoke(invert, [str(loose), "--speed-kmh", repr(float(row["speed_kmh"])),
                                      "--normal-load", repr(float(row["normal_load_n"])),
                                      "--calibration", str(cal)])
    assert run.exit_code == 0 and run.stderr == "", run.output
    assert json.loads(run.stdout)["model"] == row["model"]
    # an option that contradicts the classifier row inside the tree: said on stderr
    run = CliRunner().invoke(invert, [str(src), "--speed-kmh", "80"])
    assert run.exit_code == 0
    assert "overrides the classifier row" in run.stderr
