"""Maxwell layers: App. G (RK4) vs App. H (analytic), Eq. 6.17, the App. I fit, App. J."""

import numpy as np
import pytest
from scipy.integrate import quad

from trispec.model.errors import ModelInputError
from trispec.model.shear import SHEAR_LAWS, shear_stress_from_rate
from trispec.model.viscoelastic import (
    deborah_number,
    ellipse_friction,
    maxwell_boundary_friction,
    maxwell_newton_friction,
    maxwell_newton_integral,
    maxwell_newton_integral_fit,
    maxwell_stress_analytic,
    maxwell_stress_rk4,
    shear_modulus_from_slope,
    shear_modulus_from_slope_pct,
    viscoelastic_friction_force,
)


def _n(law):
    return 1.8 if law == "elsharkawy_hamrock" else None


@pytest.mark.parametrize("law", ["newtonian", "elastic_plastic", "eyring"])
@pytest.mark.parametrize("xi", [0.3, 2.0, 15.0])
@pytest.mark.parametrize("deb", [0.05, 0.5, 5.0])
def test_rk4_matches_appendix_h(law, xi, deb):
    # App. G fixed-step RK4 against the analytic App. H stress fields (H.5, H.11)
    s = np.linspace(0.0, 2.0, 41)
    num = maxwell_stress_rk4(s, xi, deb, law=law)
    ana = maxwell_stress_analytic(s, xi, deb, law=law)
    tol = 2e-4 if law == "elastic_plastic" else 1e-5  # the kink of Eq. 6.4 costs RK4 its order
    np.testing.assert_allclose(num, ana, atol=tol * max(1.0, np.max(np.abs(ana))))
    f_num = ellipse_friction(xi, deb, law=law, method="rk4")
    f_ana = ellipse_friction(xi, deb, law=law, method="analytic")
    assert f_num == pytest.approx(f_ana, rel=max(tol, 5e-5))


def test_eyring_analytic_solves_the_ode():
    # H.11 satisfies D dtau/ds = xi - sinh(tau) with tau(0) = 0 (independent of RK4)
    xi, deb = 4.0, 0.7
    s = np.linspace(0.01, 2.0, 200)
    h = 1e-6
    t = maxwell_stress_analytic(s, xi, deb, "eyring")
    dt = (
        maxwell_stress_analytic(s + h, xi, deb, "eyring")
        - maxwell_stress_analytic(s - h, xi, deb, "eyring")
    ) / (2 * h)
    np.testing.assert_allclose(deb * dt, xi - np.sinh(t), atol=1e-6)
    assert maxwell_stress_analytic(0.0, xi, deb, "eyring") == 0.0


@pytest.mark.parametrize("xi", [1e3, 1e8, 1e150, 1e300])
def test_eyring_analytic_at_extreme_shear_rates(xi):
    # H.11 for xi >> 1 and s >> D: the steady Eyring stress asinh(xi), without the
    # overflow of xi^2 or the cancellation in atanh near 1 (and odd in xi)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # s0: r s / 2D = 0.1, still in the entry transient
        t = maxwell_stress_analytic(np.array([2e-4 / xi, 1.0, 100.0]), xi, 1e-3, "eyring")
    assert t[2] == pytest.approx(np.arcsinh(xi), rel=1e-12)
    assert t[1] == pytest.approx(np.arcsinh(xi), rel=1e-12)
    assert t[0] == pytest.approx(2 * np.arctanh(np.tanh(0.1)), rel=2e-3)     # xi >> 1
    assert maxwell_stress_analytic(100.0, -xi, 1e-3, "eyring") == pytest.approx(-t[2])


def test_newtonian_friction_closed_form_vs_quadrature_of_6_17():
    # Eq. I.4 against a direct 2-D integration of Eq. 6.17 with the H.5 field
    for deb in (0.1, 1.0, 4.0):
        xi = 1.7

        def inner(y, xi=xi, deb=deb):
            xp = np.sqrt(1 - y * y)
            return quad(lambda x, xi=xi, deb=deb: xi * (1 - np.exp((x - xp) / deb)), -xp, xp)[0]

        direct = 2 / np.pi * quad(inner, 0, 1, epsabs=1e-12)[0]
        assert maxwell_newton_friction(xi, deb) == pytest.approx(direct, rel=1e-8)
        assert ellipse_friction(xi, deb, "newtonian", method="rk4") == pytest.approx(
            direct, rel=1e-7
        )


def test_exact_integral_I5_against_quad():
    deb = np.array([0.02, 0.1, 0.5, 1.0, 3.0, 30.0])
    ref = [
        quad(lambda y, d=d: np.exp(-2 / d * np.sqrt(1 - y * y)), 0, 1, epsabs=1e-15, limit=200)[0]
        for d in deb
    ]
    np.testing.assert_allclose(maxwell_newton_integral(deb), ref, rtol=1e-9)
    # small-D asymptote f ~ D^2/4 (the integrand lives near Y = 1)
    assert maxwell_newton_integral(1e-3) == pytest.approx(0.25e-6, rel=1e-3)


def test_appendix_i_fit_against_numerical_integral():
    # Eq. I.6 (exponent d = 2.076, second branch g^(1/D)) vs the integral Eq. I.5
    deb = np.logspace(-3, 2, 300)
    exact = maxwell_newton_integral(deb)
    fit = maxwell_newton_integral_fit(deb)
    assert np.max(np.abs(fit - exact)) < 0.015  # Fig. I: good agreement over the range
    assert np.max(np.abs(fit - exact)[deb <= 1]) < 1e-3
    # the friction of Eq. I.7 (fit) vs I.4 (exact) is within 0.06 % for D <= 1 ...
    rel = maxwell_newton_friction(1.0, deb, "fit") / maxwell_newton_friction(1.0, deb) - 1
    assert np.max(np.abs(rel[deb <= 1])) < 6e-4
    # ... but for large D the bracket pi/2 - D + D f(D) is a small difference of large
    # terms, and the fit's 1 % error in f(D) becomes > 50 % in the friction at D = 10
    assert abs(rel[np.argmin(np.abs(deb - 10))]) > 0.5
    # the two branches meet at D = 1 within 1.2 %
    lo = 0.39 * (1 - np.exp(-((0.978 * (1 - 0.021)) ** 2.076)))
    assert lo == pytest.approx(0.231, rel=0.012)


@pytest.mark.parametrize("law", SHEAR_LAWS)
def test_viscous_limit_g_to_infinity(law):
    # G' -> inf: D -> 0 and the layer is purely viscous, F_bar -> tau_bar(xi)
    xi = np.array([0.2, 0.8, 2.0])
    deb = 1e-3 if law in ("newtonian", "eyring", "elastic_plastic") else 2e-2
    f = ellipse_friction(xi, deb, law=law, n=_n(law), method="rk4", max_steps=200000)
    steady = shear_stress_from_rate(xi, law, n=_n(law))
    np.testing.assert_allclose(f, steady, rtol=3 * deb)
    assert np.all(f <= steady + 1e-12)  # the entry build-up only lowers the mean


@pytest.mark.parametrize("law", SHEAR_LAWS)
def test_elastic_limit_large_deborah(law):
    # D -> inf: tau = xi s / D, the ellipse mean of s is 8/(3 pi)
    xi, deb = 0.5, 1e4
    f = ellipse_friction(xi, deb, law=law, n=_n(law))
    assert f == pytest.approx(8 * xi / (3 * np.pi * deb), rel=1e-3)


def test_odd_and_vectorised():
    xi = np.array([[-2.0], [1.0], [2.0]])
    deb = np.array([0.1, 1.0, 10.0])
    f = ellipse_friction(xi, deb)
    assert f.shape == (3, 3)
    np.testing.assert_allclose(f[0], -f[2])
    # Maxwell friction increases with xi and decreases with D (Fig. 6.11)
    assert np.all(np.diff(f[1:], axis=0) > 0)
    assert np.all(np.diff(f, axis=1)[1:] < 0)


def test_dimensional_force_and_deborah():
    # Eq. 6.14 and the force tau_i pi a b F_bar
    eta, vp, a, b, g = 2.0, 10.0, 5e-4, 8e-4, 45e6
    d = deborah_number(eta, vp, a, g)
    assert d == pytest.approx(eta * vp / (2 * a * g))
    gd, tau0 = 1e5, 10e6
    f = viscoelastic_friction_force(gd, eta, tau0, g, vp, a, b, law="newtonian", method="analytic")
    assert f == pytest.approx(tau0 * np.pi * a * b * maxwell_newton_friction(eta * gd / tau0, d))


def test_boundary_layer_friction_is_sum_of_microcontacts():
    # Eq. 6.19: sum of Eq. 6.17 over asperity pairs; zeros (no contact) add nothing
    ax = np.array([2e-6, 5e-6, 0.0, 1e-5])
    ay = np.array([3e-6, 5e-6, 0.0, 2e-5])
    args = dict(
        sliding_velocity=0.2,
        sum_velocity=20.0,
        layer_thickness=1e-8,
        viscosity=5.0,
        reference_stress=20e6,
        shear_modulus=45e6,
    )
    total = maxwell_boundary_friction(ax, ay, **args)
    singles = [
        viscoelastic_friction_force(0.2 / 1e-8, 5.0, 20e6, 45e6, 20.0, x, y)
        for x, y in zip(ax[[0, 1, 3]], ay[[0, 1, 3]], strict=True)
    ]
    assert total == pytest.approx(sum(singles), rel=1e-12)


def test_appendix_j_closed_form_round_trip():
    # J.4: the elastic low-slip friction f = 2 a G' S / (p_m h) reads back G'
    a, h, pm, g = 7.5e-4, 1.3e-5, 754e6, 45e6
    slope = 2 * a * g / (pm * h)
    assert shear_modulus_from_slope(slope, pm, h, a) == pytest.approx(g)
    assert shear_modulus_from_slope_pct(slope / 100, pm, h, a) == pytest.approx(g)
    # the Eq. 6.17 ellipse mean of the same elastic field is 3 pi / 4 smaller than J's exit value
    vp = 44.0
    eta = 1e6
    deb = deborah_number(eta, vp, a, g)
    s_small = 1e-4
    xi = eta * (s_small * vp / 2 / h) / 18.5e6
    f_617 = 18.5e6 * ellipse_friction(xi, deb, law="eyring") / pm
    assert (f_617 / s_small) * 3 * np.pi / 4 == pytest.approx(slope, rel=2e-3)


def test_errors():
    with pytest.raises(ModelInputError, match="deborah must be > 0"):
        ellipse_friction(1.0, 0.0)
    with pytest.raises(ModelInputError, match="Allowed values"):
        ellipse_friction(1.0, 1.0, law="bair_winer", method="analytic")
    with pytest.raises(ModelInputError, match="max_steps"):
        ellipse_friction(50.0, 1e-4, law="gecim_winer")


def test_appendix_j_reproduces_table_6_4_shear_modulus():
    # Section 6.2.3.2: G' = 45 MPa for "Ref" and "Ex" (Table 6.4) from App. J.
    # Inputs the thesis names: the measuring wheel R_wx = R_wy = 50 mm on the rail crown
    # of 300 mm (Table 5.1 row 6; flat in x), F_N = 1.2 kN, v_train = 22 m/s, the Table
    # 5.4 slope at zero slip of the "Low" class (0.07 per cent slip; "Ref" is that
    # curve), and the film thickness of the model (Nijenbanning, Eq. 3.4) for the layer.
    # The thesis does not say which velocity it put into U_Sigma: with the train speed
    # (22 m/s) App. J gives 51 MPa (Ref) and 46 MPa (Ex), i.e. 45 MPa within 14 %; with
    # the sum velocity v+ = 2 v_train of Eq. 3.1 it gives 74-81 MPa.
    from trispec.model.contact import hertz_contact
    from trispec.model.film import central_film_thickness, roelands_pressure_viscosity_coefficient

    rx, ry = 0.05, 1 / (1 / 0.05 + 1 / 0.3)
    c = hertz_contact(rx, ry, 1200.0, 230.8e9)
    assert c.mean_pressure == pytest.approx(754e6, rel=0.01)  # ~750 MPa (Table 5.1)
    for eta, z in ((0.6, 0.465), (0.55, 0.440)):  # Table 6.4 Ref, Ex
        alpha = roelands_pressure_viscosity_coefficient(eta, z)
        g = {}
        for vp in (22.0, 44.0):
            h = central_film_thickness(1200.0, vp, eta, alpha, rx, ry, 230.8e9)
            g[vp] = float(shear_modulus_from_slope_pct(0.07, c.mean_pressure, h, c.semi_axis_x))
        assert g[22.0] == pytest.approx(45e6, rel=0.15)
        assert g[44.0] > 1.6 * 45e6


def test_maxwell_hook_in_the_mixed_model_fig_6_12():
    # Table 6.4 "Ref" layer on the measuring wheel (1.2 kN) at v_train = 22 m/s (v+ = 44):
    # with G' = 45 MPa the traction curve rises more slowly at low slip than the Eyring
    # model and joins it at high slip (Fig. 6.7 vs Fig. 6.12); G' -> inf gives Eq. 3.25
    from trispec.model.mixed import traction_curve
    from trispec.model.parameters import tribo_system
    from trispec.model.viscoelastic import maxwell_ehl_friction

    sy = tribo_system("table_3_1", "tribometer_wheel", "table_6_4_ref")
    slip = np.array([0.001, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0, 2.0])
    eyr = traction_curve(sy, slip, 44.0).coefficient_of_friction
    rigid = traction_curve(
        sy, slip, 44.0, ehl_friction=maxwell_ehl_friction(1e13, method="analytic")
    ).coefficient_of_friction
    np.testing.assert_allclose(rigid, eyr, rtol=1e-4)
    visco = traction_curve(sy, slip, 44.0, ehl_friction=maxwell_ehl_friction(45e6))
    f = visco.coefficient_of_friction
    assert np.all(np.diff(f) > 0)
    assert f[0] < 0.2 * eyr[0]  # elastic start: much lower slope at zero slip
    assert f[-1] == pytest.approx(eyr[-1], rel=0.03)  # same friction at simple sliding
    ana = traction_curve(
        sy, slip, 44.0, ehl_friction=maxwell_ehl_friction(45e6, method="analytic")
    ).coefficient_of_friction
    np.testing.assert_allclose(f, ana, rtol=1e-4)  # App. G RK4 vs App. H inside the model
