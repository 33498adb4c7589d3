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
from test_rheology_stage import LOW_LAYER  # the stage tests' low layer
from trispec.simulator.rheology_layers import RheologyCurveClass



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
        # the simulated run: ~60 km/h and a load that varies about 1250 N from cycle to
        # cycle (1195-1302 N), not the nominal 80 km/h / 1200 N: the measured load is
        # never the nominal one to 0.05 N
        assert abs(ctx["speed_kmh"] - 60.0) < 5.0
        assert abs(ctx["normal_load_n"] - 1200.0) > 0.05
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


# --- refused inputs (issue: review of invert) ------------------------------------
# A small synthetic curve; most checks run before any fit, so these tests are fast.


def _write_curve(path, slip, cof, extra=""):
    path.parent.mkdir(parents=True, exist_ok=True)
    body = "".join(f"{a:.4f}\t{b:.6g}\n" for a, b in zip(slip, cof, strict=True))
    path.write_text("slip_pct\tcof\n" + body + extra)
    return path


def _bl_curve(path, sides=("traction", "braking")):
    sp = np.linspace(0.0, 15.0, 40)
    parts = [sp] if "traction" in sides else []
    if "braking" in sides:
        parts.append(-sp)
    sp = np.concatenate(parts)
    return _write_curve(path, sp, 0.3 * np.tanh(sp / 1.5))


def _tree(tmp_path, classifier=None, provenance=None):
    out = tmp_path / "out"
    curve = _bl_curve(out / "n1" / "r1" / "curves" / "0001.tsv")
    if classifier is not None:
        (out / "classifier.csv").write_text(classifier)
    if provenance is not None:
        (out / "provenance.json").write_text(provenance)
    return out, curve


HEADER = "curve_id,train_speed_kmh,normal_force_n,friction_class,valid\n"


def _invoke(args):
    return CliRunner().invoke(invert, [str(a) for a in args])


@pytest.mark.parametrize(
    "opt, value, words",
    [
        ("--speed-kmh", "0", "(0, 500] km/h"),
        ("--speed-kmh", "1e308", "(0, 500] km/h"),
        ("--speed-kmh", "nan", "(0, 500] km/h"),
        ("--normal-load", "-5", "(0, 100000] N"),
        ("--normal-load", "inf", "measuring wheel"),
        ("--viscosity", "0", "positive finite viscosity"),
        ("--viscosity", "inf", "positive finite viscosity"),
        ("--temperature", "-300", "absolute zero"),
        ("--temperature", "nan", "absolute zero"),
        ("--min-slip-pct", "nan", "finite"),
    ],
)
def test_invert_range_checks_options_before_reading(tmp_path, opt, value, words):
    curve = _bl_curve(tmp_path / "c.tsv")
    run = _invoke([curve, opt, value])
    assert run.exit_code == 2, run.output
    assert opt in run.stderr and words in run.stderr
    assert "Traceback" not in run.output and run.stdout == ""
    assert "nominal" not in run.stderr  # no note before an unrelated error


def test_invert_refuses_a_damaged_curve_with_its_line(tmp_path):
    sp = np.linspace(0.0, 15.0, 20)
    cof = 0.3 * np.tanh(sp / 1.5)
    cof[6] = 1e300
    curve = _write_curve(tmp_path / "c.tsv", sp, cof)
    run = _invoke([curve, "--speed-kmh", "80", "--normal-load", "1200"])
    assert run.exit_code == 2, run.output
    # header is line 1, the 7th data row is line 8
    assert f"{curve}, line 8" in run.stderr and "not a friction coefficient" in run.stderr
    # a non-numeric cell: numpy's "row 3, column 2" becomes the file line
    text = curve.read_text().splitlines()
    text[4] = "1.0\tabc"
    curve.write_text("\n".join(text) + "\n")
    run = _invoke([curve, "--speed-kmh", "80", "--normal-load", "1200"])
    assert run.exit_code == 2, run.output
    assert "line 5" in run.stderr and "row 3" not in run.stderr and str(curve) in run.stderr
    # non-finite values
    text[4] = "1.0\tinf"
    curve.write_text("\n".join(text) + "\n")
    run = _invoke([curve, "--speed-kmh", "80", "--normal-load", "1200"])
    assert run.exit_code == 2 and f"{curve}, line 5" in run.stderr and "finite" in run.stderr


def test_invert_bad_calibration_exits_2(tmp_path):
    curve = _bl_curve(tmp_path / "c.tsv")
    cal = tmp_path / "calibration.toml"
    cal.write_text("[wheel\n")
    run = _invoke([curve, "--calibration", cal])
    assert run.exit_code == 2, run.output
    assert str(cal) in run.stderr and "Traceback" not in run.output


def test_invert_too_few_points_names_the_tsv_and_hints_the_side(tmp_path):
    curve = _bl_curve(tmp_path / "c.tsv", sides=("braking",))
    run = _invoke([curve, "--speed-kmh", "80", "--normal-load", "1200"])
    assert run.exit_code == 2, run.output
    line = run.stderr.strip().splitlines()[-1]
    assert str(curve) in line and "usable points on the traction side" in line
    assert "--side braking" in line and len(line) < 600


@pytest.mark.parametrize("speed", ["inf", "1e308", "0", "-3"])
def test_invert_refuses_an_absurd_classifier_row(tmp_path, speed):
    out, curve = _tree(tmp_path, HEADER + f"n1/r1/0002,60,1250,low,True\n"
                                          f"n1/r1/0001,{speed},1250,low,True\n")
    run = _invoke([curve])
    assert run.exit_code == 2, run.output
    assert f"{out / 'classifier.csv'}, line 3" in run.stderr
    assert "n1/r1/0001" in run.stderr and "train_speed_kmh" in run.stderr
    assert "--speed-kmh" in run.stderr


@pytest.mark.parametrize(
    "table, words",
    [
        (None, "classifier.csv not found"),
        (HEADER + "n1/r1/0002,60,1250,low,True\n", "has no row for n1/r1/0001"),
        (HEADER + "n1/r1/0002,60,1250,low,True\nn1/r1/0001,6", "line 3"),  # truncated
        ('curve_id,train_speed_kmh\n"n1/r1/0001,60\n', "classifier.csv"),  # damaged
        ("", "classifier.csv"),  # empty
        (HEADER + "n1/r1/0001,60,1250,low,True\n", "provenance.json, line 1"),
    ],
)
def test_a_damaged_output_tree_is_a_warning_then_the_fallback(tmp_path, table, words):
    from trispec.cli.invert import curve_context

    out, curve = _tree(tmp_path, table, provenance="{not json")
    run = CliRunner().invoke(click_wrap(curve_context), [str(curve)])
    assert run.exit_code == 0, run.output
    assert words in run.stderr and "Traceback" not in run.output
    ctx = json.loads(run.stdout)
    if "provenance" in words:  # the row is used, the damaged provenance is said
        assert ctx == {"speed": 60.0, "calibration": False}
    else:
        assert ctx is None


def click_wrap(fn):
    import click

    @click.command()
    @click.argument("curve")
    def cmd(curve):
        from pathlib import Path

        ctx = fn(Path(curve))
        click.echo(json.dumps(None if ctx is None else {
            "speed": ctx["speed_kmh"], "calibration": ctx["calibration"] is not None}))

    return cmd


def test_truncated_row_falls_back_with_one_note_after_the_fit(tmp_path):
    out, curve = _tree(tmp_path, HEADER + "n1/r1/0001,,1250,low,True\n")
    run = _invoke([curve, "--model", "bl"])
    assert run.exit_code == 0, run.output
    notes = [ln for ln in run.stderr.splitlines() if "nominal" in ln]
    assert len(notes) == 1 and "nominal speed 80 km/h" in notes[0]
    assert "classifier.csv, line 2" in notes[0] and "normal load" not in notes[0]
    res = json.loads(run.stdout)
    assert res["inputs"]["normal_load_n"] == 1250.0 and res["inputs"]["speed_kmh"] == 80.0
    assert "RuntimeWarning" not in run.stderr
