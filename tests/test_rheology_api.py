"""The rheology package's layout: old names, the thesis wheel, the pure stage, imports."""

import ast
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import trispec.model.layer as L
import trispec.model.scaling as S
import trispec.pipeline.lsq as Q
import trispec.pipeline.rheology as R
from trispec.model.parameters import CONTACTS, TABLE_5_1, TRISPEC_WHEEL
from trispec.pipeline.rheology import estimates, invert, prepare, result, select, stage

REPO = Path(__file__).resolve().parents[1]

# every public name of the old single module pipeline/rheology.py (ehl_friction_force,
# a pass-through to model.thermal.thermal_eyring_friction, was removed), with the
# module that holds it now
OLD_NAMES = {
    L: "MODELS DEFAULT_VISCOSITY DEFAULT_INLET_TEMPERATURE RheologyError MeasuringContact "
    "contact_from_radii measuring_contact full_size_contact LayerRheology inlet_viscosity_at "
    "bl_cof ehl_cof mixed_cof layer_cof",
    S: "predict_traction_curve TABLE_5_1 wheel_scale_curves TemperatureSensitivity "
    "temperature_sensitivity",
    Q: "ar1_inflation batched_least_squares",
    prepare: "PreparedCurve MIN_SLIP_PCT prepare_curve",
    estimates: "TangentResult shear_stress_and_rate eyring_tangent z_from_apparent_viscosity "
    "initial_slope_per_pct",
    result: "IDENTIFIED_REL_SE InversionResult",
    select: "MAXWELL_MIN_BIC_GAIN runs_z MISFIT_RUNS_Z MISFIT_RMS_RATIO eyring_misfit choose_model",
    invert: "CHOICES MAXWELL_MAX_SHEAR_MODULUS BOUNDS fit_bl BL_NAMES EYRING_NAMES fit_eyring "
    "invert_curve fit_bl_batch fit_eyring_batch invert_many fit_class",
    stage: "STAGE_COLUMNS STAGE_PARAMETERS tsv_curve_loader result_row rheology_stage",
}


@pytest.mark.parametrize("module", list(OLD_NAMES), ids=lambda m: m.__name__)
def test_old_names_still_import_from_pipeline_rheology_as_the_same_objects(module):
    for name in OLD_NAMES[module].split():
        assert name in R.__all__, name
        assert getattr(R, name) is getattr(module, name), name
    namespace = {}
    exec("from trispec.pipeline.rheology import *", namespace)
    assert set(R.__all__) <= set(namespace)
    assert not hasattr(R, "ehl_friction_force")


def test_the_thesis_wheel_is_one_parameter_set():
    # Table 5.1 row 6 / section 6.1.2: D 100 mm, crown 50 mm, rail crown 300 mm, 1.2 kN
    w = TRISPEC_WHEEL
    assert (w.wheel_diameter_m, w.wheel_profile_radius_m, w.rail_profile_radius_m) == (
        0.100,
        0.050,
        0.300,
    )
    assert (w.youngs_modulus_pa, w.poisson_ratio, w.normal_load) == (2.1e11, 0.3, 1200.0)
    c = L.measuring_contact()
    assert c == L.measuring_contact(w, w.normal_load) == R.measuring_contact(None, 1200.0)
    assert c.mean_pressure == pytest.approx(754e6, rel=0.002)  # Table 5.1: 750 MPa
    tw = CONTACTS["tribometer_wheel"]
    assert (tw["radius_x"], tw["radius_y"], tw["normal_load"]) == (
        c.radius_x,
        c.radius_y,
        c.normal_load,
    )
    assert S.TABLE_5_1 is TABLE_5_1 and TABLE_5_1[-1][:2] == (0.050, 0.050)
    full = L.full_size_contact()
    assert full.mean_pressure == pytest.approx(750e6, rel=0.005)  # Table 5.1 row 1


def test_read_curve_tsv_is_the_one_reader_of_stage_and_cli(tmp_path):
    from trispec.pipeline.cli_invert import read_curve_tsv
    from trispec.reports.curves import write_curve_tsv

    assert read_curve_tsv is stage.read_curve_tsv
    sp, f = np.linspace(-3, 3, 13), np.linspace(-0.1, 0.1, 13)
    write_curve_tsv(tmp_path / "n" / "r" / "curves" / "0007.tsv", sp, f)
    got = stage.tsv_curve_loader(tmp_path)("n/r/7")
    np.testing.assert_allclose(got[0], sp, atol=1e-3)
    np.testing.assert_allclose(got[1], f, atol=1e-5)


def test_rheology_table_is_the_stage_without_files(tmp_path, monkeypatch):
    """rheology_table reads and writes nothing; rheology_stage is it plus OUT."""
    rng = np.random.default_rng(3)
    layer = L.LayerRheology.from_parameter_set("table_6_2_h1")
    sp = np.linspace(0.0, 14.5, 200)
    curves = {}
    rows = []
    for i in range(3):
        cid = f"n/r/{i + 1:04d}"
        curves[cid] = (
            sp,
            L.layer_cof(layer, sp, 80.0, L.measuring_contact()) + rng.normal(0, 0.002, sp.size),
        )
        rows.append(
            {
                "curve_id": cid,
                "valid": True,
                "friction_class": "low",
                "train_speed_kmh": 80.0,
                "normal_force_n": 1200.0,
            }
        )
    rows.append(
        {
            "curve_id": "n/r/0009",
            "valid": True,
            "friction_class": "low",
            "train_speed_kmh": 80.0,
            "normal_force_n": 1200.0,
        }
    )
    df = pd.DataFrame(rows)
    fits = pd.DataFrame(columns=["representative", "friction_class", "a", "b", "c"])
    calls = []
    monkeypatch.chdir(tmp_path)
    tab = R.rheology_table(
        df, curves.get, None, representative_fits=fits, progress=lambda d, n: calls.append((d, n))
    )
    assert list(tmp_path.iterdir()) == []  # nothing written
    assert calls == [(0, 3), (3, 3)]
    assert list(tab["kind"]) == ["class", "curve", "curve", "curve", "curve"]
    assert tab.iloc[-1]["model"] == "none" and "not readable" in tab.iloc[-1]["message"]
    assert set(tab["model"][:4]) == {"bl"}
    assert list(tab.columns[: len(R.STAGE_COLUMNS)]) == list(R.STAGE_COLUMNS)
    old = R.rheology_stage(tmp_path / "out", df, curves.get, None, representative_fits=fits)
    pd.testing.assert_frame_equal(tab, old)
    # the old entry point writes the bytes of the reports writer
    from trispec.reports.rheology_table import write_rheology_table

    write_rheology_table(tmp_path / "reports.csv", tab)
    written = (tmp_path / "out" / "rheology.csv").read_bytes()
    assert written == (tmp_path / "reports.csv").read_bytes()


def _imports(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):  # module level and inside functions alike
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            yield node.module


@pytest.mark.parametrize("path", ["model/layer.py", "model/scaling.py", "model/parameters.py"])
def test_model_layer_and_scaling_import_only_numpy_scipy_and_model(path):
    for name in _imports(REPO / path):
        top = name.split(".")[0]
        assert top in {
            "__future__",
            "numpy",
            "scipy",
            "dataclasses",
            "math",
            "copy",
            "types",
            "trispec",
        }, name
        if top == "trispec":
            assert name.startswith("trispec.model."), name


def test_simulator_layers_use_the_model_only():
    names = list(_imports(REPO / "simulator" / "rheology_layers.py"))
    assert "trispec.model.layer" in names
    assert not [n for n in names if n.startswith("trispec.pipeline")]


def test_the_inversion_solvers_live_in_lsq():
    # a batch of two exponentials fitted at once; the covariance shrinks with the noise
    t = np.linspace(0, 1, 40)
    truth = np.array([[1.0, 2.0], [0.5, 3.0]])
    rng = np.random.default_rng(0)
    y = truth[:, :1] * np.exp(-truth[:, 1:] * t) + rng.normal(0, 1e-3, (2, t.size))

    def resid(p, idx):
        return p[:, :1] * np.exp(-p[:, 1:] * t) - y[idx]

    x, j, r, conv = Q.batched_least_squares(resid, np.ones((2, 2)), [0, 0], [10, 10])
    assert conv.all()
    np.testing.assert_allclose(x, truth, rtol=0.02)
    cov = Q.batched_covariances(j, r, np.ones_like(r, bool))
    assert np.all(np.sqrt(np.diagonal(cov, axis1=1, axis2=2)) < 0.02)
    one = Q.least_squares_with_covariance(
        lambda p: p[0] * np.exp(-p[1] * t) - y[0], [1.0, 1.0], np.zeros(2), np.full(2, 10.0)
    )
    np.testing.assert_allclose(one.x, x[0], rtol=1e-6)
