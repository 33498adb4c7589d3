"""rheology.csv from a campaign-like set of curves; the invert CLI; rheology-defined layers."""

import json

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from trispec.pipeline import rheology as R
from trispec.pipeline.rheology import invert as invert_module
from trispec.cli.invert import invert, read_curve_tsv
from trispec.reports.curves import write_curve_tsv
from trispec.simulator.rheology_layers import RheologyCurveClass, cof_for_class, rheology_cof

CAL_TOML = {  # the simulator's calibration.toml mapping (sample_data values)
    "measuring_wheel": {"diameter_m": 0.1, "profile_radius_m": 0.05},
    "rail": {"profile_radius_m": 0.3},
    "material": {"youngs_modulus_pa": 2.1e11, "poisson_ratio": 0.3},
}
LOW_LAYER = {
    "model": "eyring",
    "eyring_stress": 12e6,
    "viscosity": 0.6,
    "pressure_viscosity_index": 0.46,
    "temperature_viscosity_index": 1.2,
    "inlet_temperature": 10.0,
}
HIGH_LAYER = {"model": "bl", "boundary_friction": 0.30, "elastic_plastic_slip": 0.004}


def cycle(layer, speed_kmh, seed, noise=0.002):
    """One measuring cycle as the contract writes it: traction up/down, braking up/down."""
    up = np.linspace(0.0, 14.5, 250)
    sp = np.concatenate([up, up[::-1], -up, -up[::-1]])
    rng = np.random.default_rng(seed)
    v = speed_kmh + rng.normal(0, 0.3, sp.size)  # speed wanders within the cycle
    f = rheology_cof(layer, sp, v, 1200.0, CAL_TOML) + rng.normal(0, noise, sp.size)
    return sp, f


def test_rheology_layer_matches_forward_model_and_dispatch():
    sp = np.array([-5.0, 0.0, 0.5, 5.0])
    f = rheology_cof("table_6_4_ref", sp, 80.0, 1200.0, CAL_TOML)
    r = R.LayerRheology.from_parameter_set("table_6_4_ref")
    idx = [0, 2, 3]
    np.testing.assert_allclose(f[idx], R.layer_cof(r, sp[idx], 80.0, R.measuring_contact()))
    assert f[1] == 0 and f[0] < 0  # braking: S and v+ of Eq. 3.21 with negative creepage
    assert np.all(rheology_cof(HIGH_LAYER, sp, 0.0) == 0)  # standstill
    cls = RheologyCurveClass(a=0.065, b=0.83, c=5.16, a_sd=0.0, rheology=HIGH_LAYER)
    np.testing.assert_allclose(
        cof_for_class(cls, sp, 80.0, 0.065, 0.83, 5.16, 1200.0, None), R.bl_cof(sp, 0.30, 0.004)
    )


def _campaign():
    """A campaign-like classifier and curves: a low class from LOW_LAYER, a BL high class."""
    # a campaign whose low class was generated from a chosen rheology (and a BL high class)
    rows, curves = [], {}
    for i in range(6):
        layer, cls = (LOW_LAYER, "low") if i < 4 else (HIGH_LAYER, "high")
        cid = f"2008-10-14_x/225815/{i + 1:04d}"
        curves[cid] = cycle(layer, 80.0, seed=i)
        rows.append(
            {
                "curve_id": cid,
                "valid": "true" if i != 3 else "false",
                "friction_class": cls,
                "train_speed_kmh": 80.0,
                "normal_force_n": 1200.0,
            }
        )
    rows.append(
        {
            "curve_id": "2008-10-14_x/225815/0099",
            "valid": "true",
            "friction_class": "low",
            "train_speed_kmh": 80.0,
            "normal_force_n": 1200.0,
        }
    )
    curves["2008-10-14_x/225815/0098"] = curves["2008-10-14_x/225815/0001"]
    rows.append(
        {
            "curve_id": "2008-10-14_x/225815/0098",
            "valid": "true",  # no speed
            "friction_class": "low",
            "train_speed_kmh": float("nan"),
            "normal_force_n": 1200.0,
        }
    )
    df = pd.DataFrame(rows)
    fits = pd.DataFrame(
        [{"representative": "High 1", "friction_class": "high", "a": 0.37, "b": 0.98, "c": 7.58}]
    )  # Table 5.5 High 1
    return df, curves, fits


def test_campaign_low_layer_comes_back_in_rheology_csv(tmp_path):
    df, curves, fits = _campaign()
    tab = R.rheology_stage(tmp_path, df, lambda cid: curves[cid], None, representative_fits=fits)
    back = pd.read_csv(tmp_path / "rheology.csv")
    # class row, representative, 3 valid low, 1 unreadable, 1 without speed
    assert len(back) == len(tab) == 1 + 1 + 3 + 1 + 1
    nospeed = back[back["message"].fillna("").str.contains("no positive train speed")]
    assert len(nospeed) == 1 and nospeed.iloc[0]["model"] == "none"
    cl = back[back["kind"] == "class"].iloc[0]
    assert cl["model"] == "eyring" and "joint fit of 3 curves" in cl["reason"]
    assert cl["eyring_stress_pa"] == pytest.approx(12e6, rel=0.05)
    low = back[(back["kind"] == "curve") & (back["model"] != "none")]
    assert list(low["model"]) == ["eyring"] * 3
    assert np.all(low["eyring_stress_pa_status"] == "fitted")
    np.testing.assert_allclose(low["eyring_stress_pa"], 12e6, rtol=0.10)
    np.testing.assert_allclose(low["pressure_viscosity_index"], 0.46, rtol=0.05)
    assert np.all(low["viscosity_pa_s_status"] == "fixed")
    assert np.all(low["eyring_stress_pa_se"] > 0)
    bad = back[back["curve_id"].str.endswith("0099")].iloc[0]
    assert bad["model"] == "none" and "not readable" in bad["message"]
    rep = back[back["kind"] == "representative"].iloc[0]
    assert rep["curve_id"] == "representative/High 1" and rep["model"] in R.MODELS
    assert isinstance(rep["reason"], str) and "BIC" in rep["reason"]


def test_per_curve_fits_on_a_process_pool_equal_the_serial_ones(tmp_path):
    """The inversion mapped over other processes (run --workers N) changes nothing.

    The curves go out in parts (``invert.BULK_PART_CURVES``), each one batched task.
    """
    from concurrent.futures import ProcessPoolExecutor

    df, curves, fits = _campaign()
    kw = dict(representative_fits=fits, write=False)
    serial = R.rheology_stage(tmp_path, df, lambda cid: curves[cid], None, **kw)
    calls = []
    with ProcessPoolExecutor(max_workers=2) as pool:
        def mapper(func, tasks):
            tasks = list(tasks)
            calls.append(len(tasks))
            return list(pool.map(func, tasks))

        pooled = R.rheology_stage(tmp_path, df, lambda cid: curves[cid], None, mapper=mapper,
                                  **kw)
    # the representative and the three valid low curves in two parts, then the Maxwell-Eyring
    # fit of the one curve the screen sends there (the representative: Eyring at a bound)
    assert calls == [2, 1]
    pd.testing.assert_frame_equal(serial, pooled)


def test_per_curve_fits_on_a_dask_cluster_equal_the_serial_ones(tmp_path):
    """The runner's mapper for run --scheduler: the per-curve fits on dask workers."""
    distributed = pytest.importorskip("dask.distributed")
    from trispec.pipeline.executor import mapper as _mapper

    df, curves, fits = _campaign()
    kw = dict(representative_fits=fits, write=False)
    serial = R.rheology_stage(tmp_path, df, lambda cid: curves[cid], None, **kw)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client, _mapper(1, client) as mapper:
        assert mapper is not None
        on_cluster = R.rheology_stage(tmp_path, df, lambda cid: curves[cid], None,
                                      mapper=mapper, **kw)
    pd.testing.assert_frame_equal(serial, on_cluster)


def test_invert_cli_bl_and_auto(tmp_path):
    sp, f = cycle(HIGH_LAYER, 80.0, seed=11)
    path = tmp_path / "0001.tsv"
    write_curve_tsv(path, sp, f)
    np.testing.assert_allclose(read_curve_tsv(path)[0], sp, atol=1e-3)
    cal = tmp_path / "calibration.toml"
    cal.write_text(
        "[force]\nfx_newton_per_volt = 400.0\nfy_newton_per_volt = 400.0\n"
        "fz_newton_per_volt = 800.0\n[measuring_wheel]\ndiameter_m = 0.100\n"
        "encoder_pulses_per_rev = 1024\nprofile_radius_m = 0.050\n[train_wheel]\n"
        "diameter_m = 0.920\nencoder_pulses_per_rev = 5000\n[cor_sensor]\npulses_per_m = 1800.0\n"
        "[rail]\nprofile_radius_m = 0.300\n[material]\nyoungs_modulus_pa = 2.1e11\n"
        "poisson_ratio = 0.3\n"
    )
    run = CliRunner().invoke(
        invert,
        [
            str(path),
            "--model",
            "bl",
            "--calibration",
            str(cal),
            "--normal-load",
            "1200",
            "--speed-kmh",
            "80",
        ],
    )
    assert run.exit_code == 0, run.output
    assert run.stderr == ""  # everything given: nothing assumed
    out = json.loads(run.stdout)
    assert out["model"] == "bl"
    assert out["f_c"] == pytest.approx(0.30, rel=0.03)
    assert out["s_ep_pct"] == pytest.approx(0.4, rel=0.10)
    run = CliRunner().invoke(invert, [str(path)])
    # outside an output tree without --normal-load / --speed-kmh: the nominal values,
    # said on stderr (the JSON on stdout stays clean)
    assert run.exit_code == 0 and json.loads(run.stdout)["model"] == "bl"
    assert "nominal normal load 1200 N" in run.stderr and "nominal speed 80 km/h" in run.stderr
    assert json.loads(run.stdout)["inputs"]["sources"]["speed_kmh"] == "nominal default"
    bad = tmp_path / "bad.tsv"
    bad.write_text("slip\tmu\n1\t2\n")
    run = CliRunner().invoke(invert, [str(bad)])
    assert run.exit_code != 0 and "header" in run.output
    run = CliRunner().invoke(invert, [str(path), "--model", "newton"])
    assert run.exit_code != 0 and "newton" in run.output


def test_simulated_campaign_gives_its_rheology_back(tmp_path):
    # the recorder simulator with a low class generated from a chosen rheology (the
    # friction model at the wheel's contact, speed and load), processed by the pipeline
    # end to end, then inverted: rheology.csv holds that rheology
    from trispec.ingest.calibration import load_calibration
    from trispec.process import process_campaign as run_campaign
    from trispec.simulator import SimConfig, simulate_campaign
    from trispec.simulator.config import CURVE_CLASSES, NightSpec, Realities

    classes = dict(CURVE_CLASSES)
    classes["Low rheology"] = RheologyCurveClass(a=0.05, b=0.8, c=5.0, a_sd=0.0, rheology=LOW_LAYER)
    cfg = SimConfig(
        seed=5,
        nights=(
            NightSpec(
                "2008-10-14_hoekselijn",
                "hoekselijn",
                runs=1,
                classes=("Low rheology", "High 1"),
                video_runs=(),
            ),
        ),
        run_duration_s=90.0,
        realities=Realities.only("vibration_noise", "spikes", "time_jitter"),
        video=False,
        curve_classes=classes,
    )
    sim = simulate_campaign(tmp_path / "sim", cfg)
    truth = pd.read_csv(sim.truth_dir / "cycles.csv")
    assert (truth["class_name"] == "Low rheology").sum() >= 2
    out = tmp_path / "out"
    run_campaign(sim.campaign_dir, out, skip=frozenset({"clips", "pictures", "mcap", "report"}))
    df = pd.read_csv(out / "classifier.csv")
    cal = load_calibration(sim.campaign_dir / "calibration.toml")
    tab = R.rheology_stage(out, df, None, cal)
    back = pd.read_csv(out / "rheology.csv")
    low = back[back["kind"] == "curve"]
    assert len(low) == len(tab[tab["kind"] == "curve"]) >= 3
    assert set(low["model"]) == {"eyring"}, list(low["reason"])
    # each curve: tau_0 within 2.5 standard errors where called identified
    ok = low["eyring_stress_pa_status"] == "fitted"
    dev = np.abs(low["eyring_stress_pa"] - LOW_LAYER["eyring_stress"]) / low["eyring_stress_pa_se"]
    assert np.all(dev[ok] < 2.5), list(
        zip(low["eyring_stress_pa"], low["eyring_stress_pa_se"], strict=True)
    )
    # the class as one layer: the chosen rheology back
    cl = back[back["kind"] == "class"].iloc[0]
    assert cl["curve_id"] == "class/low" and cl["model"] == "eyring", cl["reason"]
    assert cl["eyring_stress_pa"] == pytest.approx(LOW_LAYER["eyring_stress"], rel=0.10)
    assert cl["pressure_viscosity_index"] == pytest.approx(0.46, rel=0.05)
    assert cl["eyring_stress_pa_status"] == "fitted"


def test_a_failing_worker_pool_falls_back_to_serial_fits(tmp_path, monkeypatch):
    """With --workers N and a broken pool, rheology.csv still comes, fitted here."""
    import contextlib
    import types
    from pathlib import Path

    from trispec import process as runner

    df, curves, fits = _campaign()
    for cid, (sp, f) in curves.items():
        night, run, seq = cid.split("/")
        write_curve_tsv(tmp_path / night / run / "curves" / f"{seq}.tsv", sp, f)
    fits.to_csv(tmp_path / "representative_fits.csv", index=False)

    @contextlib.contextmanager
    def broken(workers, scheduler):
        def mapper(func, tasks):
            raise RuntimeError("A process in the process pool was terminated abruptly")
        yield mapper

    monkeypatch.setattr(runner, "mapper", broken)
    from trispec.pipeline.config import Config

    campaign = types.SimpleNamespace(
        calibration=Path(__file__).resolve().parents[1] / "sample_data" / "campaign"
        / "calibration.toml")
    result = types.SimpleNamespace(campaign=campaign, classifier=df, config=Config(),
                                   statistics=types.SimpleNamespace(representative_fits=fits))
    with pytest.warns(UserWarning, match="fitting serially"):
        back = runner._rheology(tmp_path, result, None, workers=2)
    assert (back["kind"] == "curve").sum() == 5 and (back["kind"] == "class").sum() == 1
    low = back[(back["kind"] == "curve") & (back["model"] != "none")]
    np.testing.assert_allclose(low["eyring_stress_pa"], 12e6, rtol=0.10)


def test_loads_below_the_minimum_give_a_none_row_naming_the_load(tmp_path):
    """Finding 3: 0 < F_N < 0.05 N rounded to a 0 N contact and the stage raised."""
    cv = {"a": cycle(LOW_LAYER, 80.0, seed=1), "b": cycle(LOW_LAYER, 80.0, seed=2)}
    df = pd.DataFrame({"curve_id": ["a", "b"], "valid": "true", "friction_class": "low",
                       "train_speed_kmh": 80.0, "normal_force_n": [1200.0, 0.04]})
    tab = R.rheology_table(df, cv.get, representative_fits=pd.DataFrame())
    rows = tab.set_index("curve_id")
    assert rows.loc["a", "model"] == "eyring"
    assert rows.loc["b", "model"] == "none" and "0.04 N" in rows.loc["b", "reason"]
    with pytest.raises(R.RheologyError, match="0.04 N"):
        invert_module.contacts_for_loads(None, [1200.0, 0.04])
    path = tmp_path / "0001.tsv"
    write_curve_tsv(path, *cv["a"])
    run = CliRunner().invoke(invert, [str(path), "--normal-load", "0.04", "--speed-kmh", "80"])
    assert run.exit_code == 2 and "0.04 N" in run.output and "np.float64" not in run.output


def test_a_loader_of_non_numbers_gives_a_none_row():
    """Finding 8: the stage guarded the loader call, not the curve it returned."""
    df = pd.DataFrame({"curve_id": ["a"], "valid": "true", "friction_class": "low",
                       "train_speed_kmh": 80.0, "normal_force_n": 1200.0})
    tab = R.rheology_table(df, lambda c: ("ab", "cd"), representative_fits=pd.DataFrame())
    assert list(tab["model"]) == ["none"] and "curve not readable" in tab["message"].iloc[0]
