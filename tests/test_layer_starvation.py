"""Starvation (Eq. 3.42-3.44) in the chapter-6 layer forward model (``model.layer``).

The closed forms are written out here from the thesis (Moes numbers Eq. 3.2, Roelands
``alpha`` Eq. 3.3, ``gamma`` Eq. 3.44, ``R`` Eq. 3.42 with the gamma-th root of
Chevalier et al., see ``model.starvation``) rather than taken from the code under test.
"""

import math

import numpy as np
import pytest

from trispec.model.film import central_film_thickness
from trispec.model.layer import (
    LayerRheology,
    RheologyError,
    ehl_cof,
    layer_cof,
    layer_film_thickness,
    measuring_contact,
    operating_points,
)
from trispec.model.starvation import starvation_film_reduction
from trispec.model.thermal import (
    temperature_viscosity_coefficient,
    thermal_eyring_friction,
    thermal_load_parameter,
    thermal_reduction_factor,
)

C = measuring_contact()  # the thesis wheel at 1.2 kN (p_m 754 MPa)
SPEED = 79.2  # km/h, 22 m/s of chapter 6
SLIP = np.array([0.3, 1.0, 3.0, 8.0, 15.0])  # field slip [%]


def gamma_eq_3_44(viscosity, z, sum_velocity, contact=C):
    """Eq. 3.44 from the Moes numbers of Eq. 3.2 at the inlet viscosity (own closed form)."""
    alpha = z * math.log(viscosity / 6.31e-5) / 1.96e8  # Roelands slope at p = 0
    e, rx = contact.reduced_modulus, contact.radius_x
    u = viscosity * np.asarray(sum_velocity) / (e * rx)
    m = contact.normal_load / (e * rx**2) * u**-0.75
    lub = alpha * e * u**0.25
    kappa = contact.semi_axis_x / contact.semi_axis_y
    return (2.4 + 0.13 * np.sqrt(m / lub)) * kappa**-0.6, np.sqrt(m / lub)


def flooded_iso_film(r, vp):
    alpha = r.pressure_viscosity_index * math.log(r.viscosity / 6.31e-5) / 1.96e8
    return central_film_thickness(
        C.normal_load, vp, r.viscosity, alpha, C.radius_x, C.radius_y, C.reduced_modulus
    )


@pytest.mark.parametrize("name", ["table_6_3_l1", "table_6_4_ref"])
def test_no_oil_layer_is_the_flooded_model_bit_for_bit(name):
    flooded = LayerRheology.from_parameter_set(name)
    assert flooded.oil_inlet_thickness is None
    f = layer_cof(flooded, SLIP, SPEED, C)
    # the flooded model composed by hand: Nijenbanning film x Pandey C, then App. D
    _, s, vp = operating_points(SLIP, SPEED)
    r = flooded
    q = thermal_load_parameter(
        temperature_viscosity_coefficient(
            r.viscosity, r.inlet_temperature, r.temperature_viscosity_index
        ),
        r.viscosity,
        vp,
    )
    h = flooded_iso_film(r, vp) * thermal_reduction_factor(q, s)
    want = thermal_eyring_friction(
        s, vp, h, C.mean_pressure, C.area, C.semi_axis_x, C.semi_axis_y, r.eyring_stress,
        r.viscosity, r.inlet_temperature, r.pressure_viscosity_index,
        r.temperature_viscosity_index, shear_modulus=r.shear_modulus,
    ).friction_force / C.normal_load
    np.testing.assert_array_equal(f, want)
    # an infinite oil supply is the flooded contact exactly (R = 1)
    f_inf = layer_cof(r.replace(oil_inlet_thickness=np.inf), SLIP, SPEED, C)
    np.testing.assert_array_equal(f_inf, f)


def test_reduction_factor_limits_in_closed_form():
    r = LayerRheology.from_parameter_set("table_6_3_l1", heating=False)
    _, s, vp = operating_points(SLIP, SPEED)
    h_ff = flooded_iso_film(r, vp)
    g, sqrt_ml = gamma_eq_3_44(r.viscosity, r.pressure_viscosity_index, vp)
    # the viscous chapter-6 layer on the small wheel has sqrt(M/L) ~ 0.4, below the
    # 1..16 that Eq. 3.44 was fitted to (an extrapolation, documented in model.layer);
    # gamma stays inside the "2 to 5" that Chevalier et al. [55] observed
    assert np.all((sqrt_ml > 0.3) & (sqrt_ml < 1))
    assert np.all((g > 2) & (g < 5))

    def film(h_oil):
        return layer_film_thickness(
            C, vp, s, r.viscosity, r.pressure_viscosity_index, r.inlet_temperature,
            r.temperature_viscosity_index, False, oil_inlet_thickness=h_oil,
        )

    for ratio in (0.05, 0.5, 1.0, 2.0, 30.0):  # Eq. 3.42 itself, gamma-th root
        np.testing.assert_allclose(
            film(ratio * h_ff) / h_ff, ratio / (1 + ratio**g) ** (1 / g), rtol=1e-12
        )
    # plenty of oil: R -> 1, with 1 - R = r'^-gamma / gamma to first order
    big = 30.0
    np.testing.assert_allclose(1 - film(big * h_ff) / h_ff, big**-g / g, rtol=5e-3)
    # little oil: the film is the supplied layer, 1 - h_c/h_oil = r'^gamma / gamma
    small = 0.05
    np.testing.assert_allclose(1 - film(small * h_ff) / (small * h_ff), small**g / g, rtol=5e-3)
    # one oil layer for all slips: the film saturates at it (Fig. 3.28 plateau)
    h_oil = 0.2e-6
    np.testing.assert_allclose(film(h_oil), h_oil, rtol=1e-3)


def test_with_heating_the_starvation_acts_on_the_thermally_reduced_flooded_film():
    # Eq. 3.42 against the fully flooded film of the heated inlet, h_cff = C h_iso
    # (the order chosen in model.layer.layer_film_thickness)
    r = LayerRheology.from_parameter_set("table_6_3_l1")
    _, s, vp = operating_points(SLIP, SPEED)
    args = (C, vp, s, r.viscosity, r.pressure_viscosity_index, r.inlet_temperature,
            r.temperature_viscosity_index)
    q = thermal_load_parameter(
        temperature_viscosity_coefficient(r.viscosity, 10.0, r.temperature_viscosity_index),
        r.viscosity, vp,
    )
    c = thermal_reduction_factor(q, s)
    assert np.all(c < 0.5)  # the viscous layer at 22 m/s: strong inlet heating
    h_cff = c * flooded_iso_film(r, vp)
    np.testing.assert_allclose(layer_film_thickness(*args, True), h_cff, rtol=1e-12)
    g, _ = gamma_eq_3_44(r.viscosity, r.pressure_viscosity_index, vp)
    for h_oil in (3e-6, 1e-6, 0.1e-6):
        rr = h_oil / h_cff
        np.testing.assert_allclose(
            layer_film_thickness(*args, True, h_oil), rr / (1 + rr**g) ** (1 / g) * h_cff,
            rtol=1e-12,
        )
    # a severely starved film is the supplied layer, heated or not (Fig. 3.28 plateau)
    for heating in (True, False):
        np.testing.assert_allclose(layer_film_thickness(*args, heating, 20e-9), 20e-9, rtol=1e-3)
    # ... and always below it and below the flooded film
    h = layer_film_thickness(*args, True, 2e-6)
    assert np.all(h < 2e-6) and np.all(h < h_cff)


@pytest.mark.parametrize("h_oil", [4e-6, 1.5e-6, 0.5e-6])
def test_isothermal_eyring_traction_of_a_starved_layer_in_closed_form(h_oil):
    # Isothermal full-film Eyring (Eq. 3.25 with A_H = pi a b, F_H = F_N):
    #   f = (A tau_0 / F_N) asinh(eta(p_m) gd / tau_0),  gd = S v+ / (2 h_c).
    # Starving the inlet divides h_c by R (Eq. 3.42) and leaves A, tau_0, eta(p_m)
    # alone, so with X = sinh(f_ff F_N / (A tau_0)):
    #   f_starved = (A tau_0 / F_N) asinh(X / R)  >  f_ff,
    # and deep in the Eyring regime (X >> 1) f_starved - f_ff -> (A tau_0 / F_N) ln(1/R).
    r = LayerRheology.from_parameter_set("table_6_3_l1", heating=False)
    _, s, vp = operating_points(SLIP, SPEED)
    h_ff = flooded_iso_film(r, vp)
    g, _ = gamma_eq_3_44(r.viscosity, r.pressure_viscosity_index, vp)
    rr = h_oil / h_ff
    red = rr / (1 + rr**g) ** (1 / g)
    k = C.area * r.eyring_stress / C.normal_load  # the plateau scale of the COF
    f_ff = layer_cof(r, SLIP, SPEED, C)
    f_st = layer_cof(r.replace(oil_inlet_thickness=h_oil), SLIP, SPEED, C)
    want = k * np.arcsinh(np.sinh(f_ff / k) / red)
    np.testing.assert_allclose(f_st, want, rtol=1e-9)
    assert np.all(f_st > f_ff)  # thinner film, higher shear rate, more traction
    deep = np.sinh(f_ff / k) > 20  # Eyring regime (from 3 % slip on here)
    assert deep.sum() >= 3
    np.testing.assert_allclose((f_st - f_ff)[deep], k * np.log(1 / red[deep]), rtol=0.01)


@pytest.mark.parametrize("name", ["table_6_3_l1", "table_6_4_ref"])
def test_starved_heated_layers_rise_and_the_whole_model_agrees(name):
    # thermal Eyring and Maxwell-Eyring: the starved curve lies above the flooded one
    # (Fig. 3.28/3.30); on the measuring wheel h_c/sigma stays large, so the mixed model
    # (load sharing of App. D with the hooks of model.thermal and model.starvation) is
    # full film: h_c/sigma ~ 15-19 on the Table 3.1 roughness, F_C/F_N < 1e-50
    r = LayerRheology.from_parameter_set(name)
    st = r.replace(oil_inlet_thickness=1.5e-6)  # about half the heated flooded film
    f_ff = layer_cof(r, SLIP, SPEED, C)
    f_st = layer_cof(st, SLIP, SPEED, C)
    assert np.all(f_st > f_ff * 1.02)
    mixed = layer_cof(st, SLIP, SPEED, C, method="mixed")
    np.testing.assert_allclose(mixed, f_st, rtol=1e-9)
    # isothermal: the field is the starvation hook of model.starvation, nothing else
    iso = r.replace(heating=False)
    hook = layer_cof(iso, SLIP, SPEED, C, method="mixed",
                     film_reduction=starvation_film_reduction(1.5e-6))
    field = layer_cof(iso.replace(oil_inlet_thickness=1.5e-6), SLIP, SPEED, C, method="mixed")
    np.testing.assert_array_equal(field, hook)


def test_oil_layer_broadcasts_over_a_batch():
    r = LayerRheology.from_parameter_set("table_6_3_l2")
    oil = np.array([[np.inf], [3e-6], [1e-6]])
    args = (r.eyring_stress, r.viscosity, r.pressure_viscosity_index,
            r.temperature_viscosity_index, r.inlet_temperature)
    batch = ehl_cof(SLIP[None, :], SPEED, C, *args, oil_inlet_thickness=oil)
    assert batch.shape == (3, SLIP.size)
    for k in range(3):
        one = ehl_cof(SLIP, SPEED, C, *args, oil_inlet_thickness=float(oil[k, 0]))
        np.testing.assert_allclose(batch[k], one, rtol=1e-9)
    np.testing.assert_array_equal(batch[0], ehl_cof(SLIP, SPEED, C, *args))


def test_bad_oil_layers_are_refused_with_a_reason():
    for bad in (0.0, -1e-6, float("nan"), "thin"):
        with pytest.raises(RheologyError, match="oil_inlet_thickness"):
            LayerRheology.from_parameter_set("table_6_3_l1", oil_inlet_thickness=bad)
    bl = LayerRheology.from_parameter_set("table_6_2_h1", oil_inlet_thickness=1e-6)
    with pytest.raises(RheologyError, match="BL layer"):
        layer_cof(bl, SLIP, SPEED, C)
