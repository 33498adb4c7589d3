"""The fast rheology stage (issue 13 item 2) gives the answers of the per-curve path.

The bulk stage (``invert_many`` / ``rheology_table``: ``batch.FullFilmBatch`` with the
implicit Jacobian and warm-started fixed point, Maxwell-Eyring only where the score
test lets ``G'`` be identified, the curves in parts on a mapper, the contact once per
load, the class fit started from the per-curve fits) against the reference, the
per-curve path ``invert_curve(..., model="auto")`` (scipy per curve and model,
forward-difference Jacobians of the whole model); and the pieces that make the bulk
fast against the plain model they replace.
"""

import dataclasses
import math

import numpy as np
import pytest
from test_rheology_choice import field_noise_curves

from trispec.model import viscoelastic
from trispec.model.layer import ehl_cof, measuring_contact
from trispec.pipeline import rheology as R
from trispec.pipeline.rheology import batch as B
from trispec.pipeline.rheology import invert as I

WHEEL = measuring_contact(None, 1200.0)
PARAMS = ("f_c", "s_ep_pct", "eyring_stress_pa", "pressure_viscosity_index",
          "temperature_viscosity_index", "shear_modulus_pa")


def _batch_inputs(k=12, n=40, seed=1):
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(0.3, 15.0, (k, n)), axis=1)
    v = rng.uniform(40.0, 120.0, k)
    contacts = WHEEL.with_loads(np.round(rng.uniform(900.0, 1500.0, k), 1))
    p = np.column_stack([
        np.log(rng.uniform(5e6, 25e6, k)), rng.uniform(0.4, 0.6, k), rng.uniform(1.0, 2.5, k),
        np.log(rng.uniform(2e7, 1e9, k)),
    ])
    y = rng.normal(0.05, 0.01, (k, n))
    w = rng.uniform(1.0, 3.0, (k, n))
    return x, v, contacts, p, y, w


def _stacked(contacts):
    return dataclasses.replace(contacts[0], **{
        f.name: np.array([[getattr(c, f.name)] for c in contacts])
        for f in dataclasses.fields(contacts[0])
    })


@pytest.mark.parametrize("maxwell", [False, True])
def test_full_film_batch_is_ehl_cof_point_for_point(maxwell):
    x, v, contacts, p, y, w = _batch_inputs()
    model = B.FullFilmBatch(x, y, w, v, contacts, viscosity=0.6, inlet_temperature=10.0,
                            maxwell=maxwell)
    q = p[:, : model.p]
    r, _ = model.evaluate(q, np.arange(len(v)))
    g = np.exp(p[:, 3:4]) if maxwell else np.inf
    ref = ehl_cof(x, v[:, None], _stacked(contacts), np.exp(p[:, :1]), 0.6, p[:, 1:2],
                  p[:, 2:3], 10.0, g, maxwell_method="table")
    np.testing.assert_array_equal(r, w * (ref - y))  # the batched ehl_cof, bit for bit
    for i in (0, 5, 11):  # and each curve on its own, to round-off
        one = ehl_cof(x[i], v[i], contacts[i], np.exp(p[i, 0]), 0.6, p[i, 1], p[i, 2], 10.0,
                      np.exp(p[i, 3]) if maxwell else np.inf, maxwell_method="table")
        np.testing.assert_allclose(r[i] / w[i] + y[i], one, rtol=1e-12, atol=0)


@pytest.mark.parametrize("maxwell", [False, True])
def test_warm_started_fixed_point_agrees_with_the_cold_one(maxwell):
    x, v, contacts, p, y, w = _batch_inputs(seed=2)
    kw = dict(viscosity=0.6, inlet_temperature=10.0, maxwell=maxwell)
    model = B.FullFilmBatch(x, y, w, v, contacts, **kw)
    exact = B.FullFilmBatch(x, y, w, v, contacts, xtol=1e-11, **kw)  # the root itself
    rows = np.arange(len(v))
    q = p[:, : model.p]
    _, state = model.evaluate(q, rows)
    for shift in (1e-6, 1e-3, 0.05):  # a late and an early Levenberg-Marquardt step
        q2 = q + shift * np.array([1.0, 0.3, -0.5, 1.0][: model.p])
        cold, st_cold = model.evaluate(q2, rows)
        warm, st_warm = model.evaluate(q2, rows, start=state)
        root, st_root = exact.evaluate(q2, rows)
        # both within the 1e-6 K of the fixed point; the warm start (tolerance
        # WARM_TOLERANCE xtol) much closer to the root than the cold solve needs to be
        np.testing.assert_allclose(st_cold[0], st_root[0], rtol=0, atol=1e-6)
        np.testing.assert_allclose(st_warm[0], st_root[0], rtol=0, atol=1e-9)
        np.testing.assert_allclose(cold / w + y, root / w + y, rtol=1e-7)
        np.testing.assert_allclose(warm / w + y, root / w + y, rtol=1e-10)


@pytest.mark.parametrize("maxwell", [False, True])
def test_implicit_jacobian_is_the_derivative_of_the_forward_model(maxwell):
    x, v, contacts, p, y, w = _batch_inputs(seed=3)
    kw = dict(viscosity=0.6, inlet_temperature=10.0, maxwell=maxwell)
    model = B.FullFilmBatch(x, y, w, v, contacts, **kw)
    exact = B.FullFilmBatch(x, y, w, v, contacts, xtol=1e-11, **kw)  # no solver noise
    rows = np.arange(len(v))
    q = p[:, : model.p]
    _, state = model.evaluate(q, rows)
    jac = model.jacobian(q, rows, state, np.full(model.p, np.inf))
    for col in range(model.p):  # central differences of the whole model (fixed point)
        h = 1e-4 * np.maximum(np.abs(q[:, col]), 1.0)
        up, dn = q.copy(), q.copy()
        up[:, col] += h
        dn[:, col] -= h
        fd = (exact.evaluate(up, rows)[0] - exact.evaluate(dn, rows)[0]) / (2 * h[:, None])
        scale = np.max(np.abs(fd), axis=1, keepdims=True)
        np.testing.assert_allclose(jac[..., col] / scale, fd / scale, rtol=0, atol=2e-4)


def test_contacts_of_many_loads_equal_with_load_bit_for_bit():
    loads = np.round(np.random.default_rng(0).uniform(300.0, 3000.0, 400), 1)
    assert WHEEL.with_loads(loads) == [WHEEL.with_load(float(f)) for f in loads]
    again = I.contacts_for_loads(None, [1200.04, 1199.96, 950.0])
    assert again[0] is again[1] and again[0] == WHEEL.with_load(1200.0)
    with pytest.raises(R.RheologyError):
        WHEEL.with_loads([1000.0, -1.0])


def test_app_h_table_built_in_parts_equals_one_build(monkeypatch):
    table = viscoelastic._eyring_table().copy()
    monkeypatch.setattr(viscoelastic, "_TABLE", [])
    monkeypatch.setattr(viscoelastic, "_TABLE_ROWS_PER_CHUNK", 10**6)  # one call
    np.testing.assert_array_equal(viscoelastic._eyring_table(), table)


def test_tangent_method_refuses_a_curve_without_a_zero_crossing():
    """A stress flat in the shear rate: no tangent crossing (it used to divide by 0)."""
    gd = np.logspace(2, 6, 40)
    with pytest.raises(R.RheologyError, match="crosses zero stress"):
        R.eyring_tangent(1e6 + 1e-3 * np.log(gd), gd)


# ------------------------------------------------------------------ bulk vs per curve


@pytest.fixture(scope="module")
def field_set():
    """Field-noise curves of Eyring, Maxwell-Eyring and BL layers, both paths' answers.

    Traction halves (``test_rheology_choice.field_noise_curves``) at 80 km/h, 1.2 kN;
    the Maxwell-Eyring layers Table 6.4 Ref-like.
    """
    out = []
    for seed in (3, 7):
        rng = np.random.default_rng(seed)
        pe = np.column_stack([rng.uniform(8e6, 16e6, 4), rng.uniform(0.43, 0.48, 4),
                              rng.uniform(1.0, 2.5, 4)])
        pm = np.column_stack([rng.uniform(15e6, 22e6, 3), rng.uniform(0.44, 0.48, 3),
                              rng.uniform(1.6, 2.4, 3), rng.uniform(30e6, 60e6, 3)])
        sp, fe = field_noise_curves(
            lambda s, p=pe: ehl_cof(s[None, :], 80.0, WHEEL, p[:, :1], 0.6, p[:, 1:2],
                                    p[:, 2:3], 10.0), 4, rng)
        _, fm = field_noise_curves(
            lambda s, p=pm: ehl_cof(s[None, :], 80.0, WHEEL, p[:, :1], 0.6, p[:, 1:2],
                                    p[:, 2:3], 10.0, p[:, 3:4]), 3, rng)
        fc, sep = rng.uniform(0.2, 0.4, (2, 1)), rng.uniform(0.002, 0.005, (2, 1))
        _, fb = field_noise_curves(lambda s, a=fc, b=sep: R.bl_cof(s[None, :], a, b), 2, rng)
        out += [(sp, f) for f in np.concatenate([fe, fm, fb])]
    bulk = R.invert_many(out, speed_kmh=80.0, normal_load=1200.0, model="auto")
    one = [R.invert_curve(sp, f, model="auto", speed_kmh=80.0, normal_load=1200.0)
           for sp, f in out]
    return out, bulk, one


def test_bulk_stage_gives_the_per_curve_answers_within_their_errors(field_set):
    _, bulk, one = field_set
    models = [b.model for b in bulk]
    assert {"eyring", "maxwell", "bl"} <= set(models), models
    strict = 0
    for ref, b in zip(one, bulk, strict=True):
        assert b.model == ref.model, (ref.reason, b.reason)
        same = all(ref.status.get(p) == b.status.get(p) for p in PARAMS)
        if not same:
            # a curve that does not identify its parameters (Maxwell-Eyring with
            # tau_0 running to a bound or G' not identified): the two solvers may stop
            # in different minima; the bulk's is then not the worse one
            assert b.bic <= ref.bic + 1e-6, (ref.status, b.status, ref.bic, b.bic)
            continue
        strict += 1
        bound = "at_bound" in ref.status.values()
        for p in PARAMS:
            if p not in b.values:
                continue
            assert math.isfinite(b.errors[p]) and b.errors[p] > 0, p
            se = min(ref.errors[p], b.errors[p])
            assert abs(ref.values[p] - b.values[p]) <= se, (p, ref.values[p], b.values[p], se)
            if ref.status[p] == "fitted" and not bound:  # the same minimum, the same error
                assert b.errors[p] == pytest.approx(ref.errors[p], rel=0.25), p
        # the same fit quality (a fit with tau_0 at its bound stops along the bound
        # where its solver does: within 1 % there)
        assert b.rms == pytest.approx(ref.rms, rel=1e-2 if bound else 1e-4)
    assert strict >= len(bulk) - 2, strict


def test_maxwell_fitted_only_where_the_screen_says_g_can_be_identified(field_set):
    curves, bulk, one = field_set
    prepared = [R.prepare_curve(sp, f) for sp, f in curves]
    eyring = R.fit_eyring_batch(prepared, [80.0] * len(prepared), [WHEEL] * len(prepared))
    screens = R.maxwell_screen(prepared, [80.0] * len(prepared), [WHEEL] * len(prepared),
                               eyring)
    for (want, why), ref, b in zip(screens, one, bulk, strict=True):
        assert ("maxwell tried" in b.reason) == want, (why, b.reason)
        assert why in b.reason
        if b.model == "maxwell" or ref.model == "maxwell":
            assert want and "maxwell tried" in ref.reason
    assert 0 < sum(w for w, _ in screens) < len(screens)


def test_parts_on_a_mapper_give_the_one_batch_answers(field_set):
    curves, bulk, _ = field_set
    tasks = []

    def mapper(func, items):
        items = list(items)
        tasks.append(len(items))
        return [func(t) for t in items]

    parts = R.invert_many(curves, speed_kmh=80.0, normal_load=1200.0, model="auto",
                          mapper=mapper)
    assert tasks == [2]
    for a, b in zip(bulk, parts, strict=True):
        assert (a.model, a.reason, a.status) == (b.model, b.reason, b.status)
        assert a.values == b.values and a.errors == b.errors


def test_class_fit_from_the_stage_fits_equals_the_fit_from_scratch(field_set):
    curves, _, _ = field_set
    eyring = [c for c in curves[:4]] + [c for c in curves[9:13]]
    prepared = [R.prepare_curve(sp, f) for sp, f in eyring]
    contacts = [WHEEL] * len(prepared)
    v = [80.0] * len(prepared)
    _, detail = I._invert_many(
        eyring, speed_kmh=80.0, normal_load=1200.0, model="auto", calibration=None,
        viscosity=R.DEFAULT_VISCOSITY, inlet_temperature=R.DEFAULT_INLET_TEMPERATURE,
        side="traction", min_slip_pct=R.MIN_SLIP_PCT, max_points=60, mapper=None)
    fits = ([detail[i][2] for i in range(8)], [detail[i][3] for i in range(8)])
    a = R.fit_class(prepared, v, contacts)
    b = R.fit_class(prepared, v, contacts, fits=fits)
    assert a.model == b.model == "eyring"
    assert a.values == b.values and a.errors == b.errors
