"""Rheology in bulk (issue 13 item 2): the batched path gives the per-curve answers.

The batched path (``invert_many``: BL, Eyring and Maxwell-Eyring fits each one
batched Levenberg-Marquardt over all curves, the App. H field tabulated) against the
per-curve path (``invert_curve``: scipy's trust-region solver per curve and model),
within the standard errors they report; and the tabulated Maxwell-Eyring field
against its quadrature.
"""

import numpy as np
import pytest

from trispec.model.viscoelastic import ellipse_friction, eyring_ellipse_friction_table
from trispec.pipeline import rheology as R

WHEEL = R.measuring_contact(None, 1200.0)
PARAMS = ("f_c", "s_ep_pct", "eyring_stress_pa", "pressure_viscosity_index",
          "temperature_viscosity_index", "shear_modulus_pa")


def _curves():
    rng = np.random.default_rng(13)
    up = np.linspace(0.05, 15.0, 300)
    sp = np.concatenate([up, up[::-1]])
    out = []
    for name, v, noise in (("table_6_4_ref", 80.0, 0.0015), ("table_6_4_ref", 60.0, 0.0015),
                           ("table_6_3_l1", 80.0, 0.002), ("table_6_3_l3", 70.0, 0.002),
                           ("table_6_2_h2", 80.0, 0.004)):
        r = R.LayerRheology.from_parameter_set(name, inlet_temperature=10.0)
        out.append((sp, R.layer_cof(r, sp, v, WHEEL) + rng.normal(0, noise, sp.size), v))
    return out


@pytest.fixture(scope="module")
def both_paths():
    curves = _curves()
    many = R.invert_many([(sp, f) for sp, f, _ in curves], speed_kmh=[v for *_, v in curves],
                         normal_load=1200.0, model="auto", min_slip_pct=0.05)
    one = [R.invert_curve(sp, f, model="auto", speed_kmh=v, normal_load=1200.0,
                          min_slip_pct=0.05) for sp, f, v in curves]
    return many, one


def test_batched_inversion_gives_the_per_curve_answers_within_their_errors(both_paths):
    many, per_curve = both_paths
    assert [m.model for m in many] == ["maxwell", "maxwell", "eyring", "eyring", "bl"], [
        m.reason for m in many
    ]
    for one, b in zip(per_curve, many, strict=True):
        assert one.model == b.model, (one.reason, b.reason)
        for p in PARAMS:
            if p not in b.values or b.status[p] != "fitted":
                continue
            assert one.status[p] == "fitted", (p, one.intervals.get(p), b.intervals.get(p))
            # same minimum: far within the standard error either reports
            diff = abs(one.values[p] - b.values[p])
            assert diff <= 0.2 * b.errors[p], (p, one.values[p], b.values[p])
            assert one.errors[p] == pytest.approx(b.errors[p], rel=0.2)


def test_batched_maxwell_fits_only_where_eyring_cannot_describe_the_curve(both_paths):
    many, _ = both_paths
    tried = ["maxwell tried" in m.reason for m in many]
    assert tried[:2] == [True, True]
    # the Eyring layers are described by Eyring within the noise: no Maxwell fit
    assert tried[2:4] == [False, False], [m.reason for m in many[2:4]]


def test_tabulated_maxwell_eyring_field_equals_the_quadrature():
    rng = np.random.default_rng(0)
    u = rng.uniform(-14.0, 60.0, 4000)  # xi up to 1e26 (a contact reaches ~1e12)
    w = rng.uniform(-18.0, 14.0, 4000)
    xi = np.exp(u) * rng.choice([-1.0, 1.0], u.size)
    d = np.hypot(1.0, xi) * np.exp(w)
    ref = ellipse_friction(xi, d, law="eyring", method="analytic")
    tab = ellipse_friction(xi, d, law="eyring", method="table")
    np.testing.assert_allclose(tab, ref, rtol=2e-4)
    np.testing.assert_array_equal(tab, eyring_ellipse_friction_table(xi, d))
    # the limits: viscous asinh(xi) for D -> 0, elastic 8 xi / (3 pi D) for D -> inf
    assert eyring_ellipse_friction_table(3.0, 1e-12) == pytest.approx(np.arcsinh(3.0), rel=1e-6)
    elastic = 8 * 3.0 / (3 * np.pi * 1e12)
    assert eyring_ellipse_friction_table(3.0, 1e12) == pytest.approx(elastic, rel=1e-6)
    assert eyring_ellipse_friction_table(0.0, 1.0) == 0.0
    with pytest.raises(ValueError, match="Allowed values"):
        ellipse_friction(1.0, 1.0, law="newtonian", method="table")


def test_forward_model_with_the_table_is_the_forward_model():
    r = R.LayerRheology.from_parameter_set("table_6_4_ref", inlet_temperature=10.0)
    sp = np.linspace(0.05, 15.0, 50)
    exact = R.layer_cof(r, sp, 80.0, WHEEL)
    fast = R.ehl_cof(sp, 80.0, WHEEL, r.eyring_stress, r.viscosity, r.pressure_viscosity_index,
                     r.temperature_viscosity_index, 10.0, r.shear_modulus, maxwell_method="table")
    np.testing.assert_allclose(fast, exact, rtol=2e-4, atol=1e-7)
