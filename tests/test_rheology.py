"""Rheology inversion (thesis chapter 6): contact, forward model, tangent method, round trips."""

from pathlib import Path

import numpy as np
import pytest

from trispec.model.mixed import mixed_friction, slide_to_roll_ratio, sum_velocity_from_train
from trispec.model.parameters import tribo_system
from trispec.model.starvation import starvation_film_reduction
from trispec.pipeline import rheology as R

REPO = Path(__file__).resolve().parents[1]
WHEEL = R.measuring_contact(None, 1200.0)
# curves straight from the forward model carry no force-filter artefact near zero slip,
# so they keep their low-slip part (the field default R.MIN_SLIP_PCT drops < 0.3 %)
UNFILTERED = 0.05


def field_curve(f_of_slip, seed, noise=0.002, n=300, spikes=6, slip_max=15.0):
    """Up-and-down traction sweep with vibration-like noise and a few spikes."""
    up = np.linspace(0.05, slip_max, n)
    sp = np.concatenate([up, up[::-1]])
    rng = np.random.default_rng(seed)
    f = f_of_slip(sp) + rng.normal(0.0, noise, sp.size)
    k = rng.choice(sp.size, spikes, replace=False)
    f[k] += rng.choice([-1.0, 1.0], spikes) * 0.05
    return sp, f


# Table 5.1: wheel geometries with the load that keeps p_m = 750 MPa (rail crown 300 mm).
TABLE_5_1 = [
    (475e-3, np.inf, 77500.0),
    (200e-3, 300e-3, 16500.0),
    (200e-3, 100e-3, 7630.0),
    (50e-3, 300e-3, 3736.0),
    (50e-3, 100e-3, 2047.0),
    (50e-3, 50e-3, 1183.0),
]


@pytest.mark.parametrize("rwx, rwy, load", TABLE_5_1)
def test_contact_reproduces_table_5_1_mean_pressure(rwx, rwy, load):
    c = R.measuring_contact(None, load, wheel_diameter_m=2 * rwx, wheel_profile_radius_m=rwy)
    assert c.mean_pressure == pytest.approx(750e6, rel=0.005)


def test_contact_from_calibration_file():
    from trispec.ingest.calibration import load_calibration

    cal = load_calibration(REPO / "sample_data" / "campaign" / "calibration.toml")
    c = R.measuring_contact(cal, 1200.0)
    assert c.radius_x == pytest.approx(0.05)
    assert c.radius_y == pytest.approx(1 / (1 / 0.05 + 1 / 0.3))
    assert c.reduced_modulus == pytest.approx(2.1e11 / (1 - 0.09))
    assert c.mean_pressure == pytest.approx(754e6, rel=0.01)  # ~750 MPa, section 6.1.2
    with pytest.raises(R.RheologyError, match="normal_load"):
        R.measuring_contact(cal, -5.0)


def test_bl_closed_form_limits():
    # Eq. 3.29 with F_C = F_N: slope f_C / S_ep at zero slip, f_C at large slip
    f = R.bl_cof(np.array([1e-6, 200.0 * 0.999]), 0.42, 0.0034)
    s = slide_to_roll_ratio(1e-6)
    assert f[0] == pytest.approx(0.42 * s / 0.0034, rel=1e-6)
    assert f[1] == pytest.approx(0.42, rel=0.01)
    assert R.bl_cof(-1.0, 0.42, 0.0034) < 0  # braking side


@pytest.mark.parametrize("layer", ["table_6_3_l1", "table_6_4_ref"])
def test_full_film_forward_equals_whole_mixed_model(layer):
    # the fast path must be the mixed model (thermal hooks) where the fluid carries F_N
    r = R.LayerRheology.from_parameter_set(layer, inlet_temperature=10.0)
    sp = np.linspace(0.05, 15.0, 40)
    fast = R.layer_cof(r, sp, 80.0, WHEEL)
    whole = R.layer_cof(r, sp, 80.0, WHEEL, method="mixed")
    np.testing.assert_allclose(fast, whole, rtol=1e-9, atol=1e-12)
    # and the model's own Maxwell hook agrees isothermally (App. H field, Eq. 6.17)
    if r.model == "maxwell":
        from trispec.model.viscoelastic import maxwell_ehl_friction

        sy = tribo_system("table_3_1", "tribometer_wheel", layer)
        s, vp = slide_to_roll_ratio(sp), sum_velocity_from_train(80 / 3.6, sp)
        ref = mixed_friction(sy, vp, s, ehl_friction=maxwell_ehl_friction(45e6, method="analytic"))
        iso = R.layer_cof(
            r.replace(heating=False, viscosity=0.6),
            sp,
            80.0,
            R.contact_from_radii(sy.radius_x, sy.radius_y, 1200.0, sy.reduced_modulus),
        )
        np.testing.assert_allclose(iso, ref.coefficient_of_friction, rtol=1e-9)


def test_tangent_method_on_exact_eyring_law():
    # tau = tau_0 asinh(eta gd / tau_0) (Eq. 3.23) in its log region: Eq. 4.3 and the
    # corrected Eq. 4.4 (ln gd_0 = ln(tau_0 / (2 eta))) give tau_0 and eta back
    tau0, eta = 15.7e6, 1e6  # Fig. 6.5: 15.7 MPa, apparent viscosity 1e6 Pa s
    gd = np.geomspace(10 * tau0 / eta, 1e4 * tau0 / eta, 80)
    t = R.eyring_tangent(tau0 * np.arcsinh(eta * gd / tau0), gd)
    assert t.eyring_stress == pytest.approx(tau0, rel=0.02)
    assert t.apparent_viscosity == pytest.approx(eta, rel=0.02)


def test_tangent_method_on_isothermal_model_curve():
    # an exact isothermal Eyring curve of the whole model on the measuring wheel (L1 of
    # Table 6.3, full film): tau_H against ln(gd) with the same Nijenbanning film
    sy = tribo_system("table_3_1", "tribometer_wheel", "table_6_3_l1")
    sp = np.geomspace(1.0, 15.0, 60)
    s, vp = slide_to_roll_ratio(sp), sum_velocity_from_train(80 / 3.6, sp)
    st = mixed_friction(sy, vp, s)
    assert np.all(st.asperity_load == 0)
    c = R.contact_from_radii(sy.radius_x, sy.radius_y, 1200.0, sy.reduced_modulus)
    tau, gd = R.shear_stress_and_rate(sp, st.coefficient_of_friction, 80.0, c, 0.6, 0.470)
    t = R.eyring_tangent(tau, gd)
    assert t.eyring_stress == pytest.approx(15.7e6, rel=0.02)
    assert t.apparent_viscosity == pytest.approx(float(sy.viscosity_at(c.mean_pressure)), rel=0.02)


@pytest.mark.parametrize("layer", ["table_6_2_h1", "table_6_2_h2"])
def test_round_trip_bl(layer):
    r = R.LayerRheology.from_parameter_set(layer)  # Table 6.2
    for seed in (1, 2):
        sp, f = field_curve(lambda x: R.layer_cof(r, x, 80.0, WHEEL), seed, noise=0.005)
        res = R.invert_curve(sp, f, model="auto", min_slip_pct=UNFILTERED)
        assert res.model == "bl", res.reason
        assert res.values["f_c"] == pytest.approx(r.boundary_friction, rel=0.03)
        assert res.values["s_ep_pct"] == pytest.approx(100 * r.elastic_plastic_slip, rel=0.10)
        assert res.status == {"f_c": "fitted", "s_ep_pct": "fitted"}
        assert 0 < res.errors["f_c"] < 0.01


EHL_CASES = [
    ("table_6_3_l1", None),
    ("table_6_3_l2", None),
    ("table_6_3_l3", None),
    ("table_6_3_l1", 5e-6),  # starved inlet (Eq. 3.42-3.44; COF +26 %), by the whole model
    ("table_6_3_l3", 5e-6),
]


@pytest.mark.parametrize("layer, oil", EHL_CASES)
def test_round_trip_eyring_with_heating(layer, oil):
    r = R.LayerRheology.from_parameter_set(layer, inlet_temperature=10.0)
    kw = {} if oil is None else dict(method="mixed", film_reduction=starvation_film_reduction(oil))
    f0 = R.layer_cof(r, np.linspace(0.05, 15, 600), 80.0, WHEEL, **kw)
    sp, f = field_curve(lambda x: np.interp(x, np.linspace(0.05, 15, 600), f0), seed=7)
    res = R.invert_curve(sp, f, model="auto", viscosity=r.viscosity, min_slip_pct=UNFILTERED)
    assert res.model == "eyring", res.reason
    assert res.status["eyring_stress_pa"] == "fitted"
    assert res.values["eyring_stress_pa"] == pytest.approx(r.eyring_stress, rel=0.10)
    assert res.status["viscosity_pa_s"] == "fixed"
    assert "maxwell not tried" in res.reason or "maxwell dropped" in res.reason
    if oil is None:  # fully flooded: z and S_0 come back too (given eta_0)
        assert res.values["pressure_viscosity_index"] == pytest.approx(
            r.pressure_viscosity_index, rel=0.05
        )
        assert res.values["temperature_viscosity_index"] == pytest.approx(
            r.temperature_viscosity_index, rel=0.15
        )


@pytest.mark.parametrize(
    "layer, noise, model", [("table_6_4_ref", 0.002, "auto"), ("table_6_4_ex", 0.0003, "maxwell")]
)
def test_round_trip_maxwell(layer, noise, model):
    # Table 6.4 layers with G' = 45 MPa (section 6.2.3.2).  "Ref" is not Eyring at low
    # slip and auto finds that; "Ex" (tau_0 = 10 MPa) at 80 km/h is matched by an Eyring
    # layer with tau_0 ~ 18 MPa to an RMS of 8e-5 in COF, so auto rightly keeps Eyring
    # and its G' comes back only when Maxwell-Eyring is asked for, on a quiet curve.
    r = R.LayerRheology.from_parameter_set(layer, inlet_temperature=10.0)
    sp, f = field_curve(lambda x: R.layer_cof(r, x, 80.0, WHEEL), seed=3, noise=noise)
    res = R.invert_curve(sp, f, model=model, viscosity=r.viscosity, min_slip_pct=UNFILTERED)
    assert res.model == "maxwell", res.reason
    if model == "auto":
        assert "maxwell tried" in res.reason
    assert res.status["shear_modulus_pa"] == "fitted"
    assert res.values["shear_modulus_pa"] == pytest.approx(45e6, rel=0.20)
    # each parameter is either recovered within its 95 % interval or flagged: never a
    # confident wrong number
    for name, true in (
        ("eyring_stress_pa", r.eyring_stress),
        ("pressure_viscosity_index", r.pressure_viscosity_index),
        ("temperature_viscosity_index", r.temperature_viscosity_index),
        ("shear_modulus_pa", r.shear_modulus),
    ):
        lo, hi = res.intervals[name]
        assert lo <= true <= hi or res.status[name] != "fitted", (name, lo, hi, true)
    assert np.isfinite(res.values["shear_modulus_app_j_pa"])


def test_maxwell_fit_of_an_eyring_curve_flags_g():
    r = R.LayerRheology.from_parameter_set("table_6_3_l2", inlet_temperature=10.0)
    sp, f = field_curve(lambda x: R.layer_cof(r, x, 80.0, WHEEL), seed=5)
    res = R.invert_curve(sp, f, model="maxwell", viscosity=0.4, min_slip_pct=UNFILTERED)
    assert res.status["shear_modulus_pa"] in ("at_bound", "not_identified")


def test_bad_inputs():
    with pytest.raises(R.RheologyError, match="Allowed values"):
        R.invert_curve(np.arange(10.0), np.ones(10), model="newton")
    with pytest.raises(R.RheologyError, match="usable points"):
        R.invert_curve(np.array([-1.0, 1.0, 2.0]), np.array([0.1, 0.1, 0.1]))
    with pytest.raises(R.RheologyError, match="must be > 0"):
        R.LayerRheology(
            "eyring",
            eyring_stress=-1.0,
            pressure_viscosity_index=0.4,
            temperature_viscosity_index=1.0,
        )


def test_temperature_sensitivity_direction():
    # section 7.2.2 / Fig. 7.6: Table 6.4 layer, S_0 = 1, G' = 45 MPa, 22 m/s, 1.2 kN:
    # friction rises when colder and falls when warmer than 10 degC
    r = R.LayerRheology.from_parameter_set(
        "table_6_4_ref", inlet_temperature=10.0, temperature_viscosity_index=1.0
    )
    ts = R.temperature_sensitivity(r, temperatures=(5.0, 10.0, 15.0), speed_kmh=79.2)
    assert ts.relative_change[1] == pytest.approx(0.0, abs=1e-12)
    assert ts.relative_change[0] > 0.05 and ts.relative_change[2] < -0.05
    assert np.all(np.diff(ts.cof.max(axis=1)) < 0)


def test_prediction_on_full_size_wheel():
    # the same layer at the same p_m (Table 5.1 row 1): BL identical, EHL via the
    # full-film model, which is the whole mixed model there too
    sp = np.linspace(0.1, 15.0, 30)
    bl = R.LayerRheology.from_parameter_set("table_6_2_h1")
    np.testing.assert_allclose(
        R.predict_traction_curve(bl, sp, 80.0), R.layer_cof(bl, sp, 80.0, WHEEL)
    )
    ey = R.LayerRheology.from_parameter_set("table_6_3_l1", inlet_temperature=10.0)
    full = R.full_size_contact()
    pred = R.predict_traction_curve(ey, sp, 80.0)
    np.testing.assert_allclose(pred, R.layer_cof(ey, sp, 80.0, full, method="mixed"), rtol=1e-9)
    assert np.max(np.abs(pred - R.layer_cof(ey, sp, 80.0, WHEEL))) > 0.005  # scale matters


def test_batched_inversion_equals_per_curve():
    # invert_many (batched Levenberg-Marquardt over curves) == invert_curve (scipy per
    # curve) on the same curves, loads and speeds; bad curves get model "none"
    layers = [
        R.LayerRheology.from_parameter_set(n, inlet_temperature=10.0)
        for n in ("table_6_3_l1", "table_6_3_l2", "table_6_2_h2")
    ]
    loads, speeds = [1150.0, 1250.0, 1200.0], [75.0, 85.0, 80.0]
    curves = []
    for i, (r, fn, v) in enumerate(zip(layers, loads, speeds, strict=True)):
        c = WHEEL.with_load(fn)
        curves.append(field_curve(lambda x, r=r, c=c, v=v: R.layer_cof(r, x, v, c), seed=20 + i))
    curves.append((np.array([1.0, 2.0]), np.array([0.1, 0.1])))
    many = R.invert_many(curves, speed_kmh=speeds + [80.0], normal_load=loads + [1200.0])
    assert [m.model for m in many] == ["eyring", "eyring", "bl", "none"]
    for m, (sp, f), fn, v in zip(many[:3], curves[:3], loads, speeds, strict=True):
        one = R.invert_curve(sp, f, speed_kmh=v, normal_load=fn)
        assert one.model == m.model
        for k, val in one.values.items():
            assert m.values[k] == pytest.approx(val, rel=1e-3), k
        assert m.status == one.status


def test_wheel_scale_curves_follow_fig_5_12_ordering():
    # Section 5.4.2.1 / Fig. 5.12: at the same p_m, rows 4-6 of Table 5.1 (50 mm wheels)
    # give nearly the same curve, rows 2-3 (200 mm) are closer to the full-size wheel
    # (row 1) than they are; checked here for a Table 6.3 layer
    assert R.TABLE_5_1 == tuple(TABLE_5_1)
    r = R.LayerRheology.from_parameter_set("table_6_3_l1", inlet_temperature=10.0)
    sp = np.array([0.5, 1.0, 2.0, 5.0, 10.0, 15.0])
    f = R.wheel_scale_curves(r, sp, 80.0)
    np.testing.assert_allclose(f[-1], R.layer_cof(r, sp, 80.0, WHEEL.with_load(1183.0)))
    d1 = np.abs(f - f[0]).max(axis=1)  # distance to the full-size wheel
    spread_456 = (f[3:].max(axis=0) - f[3:].min(axis=0)).max()
    assert spread_456 < 0.3 * d1[3:].min()
    assert d1[1] < d1[2] < d1[3] < d1[4] < d1[5]
