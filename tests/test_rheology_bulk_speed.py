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


def _serial_mapper(workers=None):
    """A mapper that runs the parts here, in order, and records each call's part count."""
    tasks = []

    def mapper(func, items):
        items = list(items)
        tasks.append(len(items))
        return [func(t) for t in items]

    if workers is not None:
        mapper.workers = workers
    return mapper, tasks


def test_parts_on_a_mapper_give_the_one_batch_answers(field_set):
    curves, bulk, _ = field_set
    mapper, tasks = _serial_mapper()
    parts = R.invert_many(curves, speed_kmh=80.0, normal_load=1200.0, model="auto",
                          mapper=mapper)
    assert tasks == [2, 2]  # BL, Eyring and the screen in parts; then the Maxwell fits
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


# ------------------------------------------------------------------ hostile curves


def _refused_where_marked(monkeypatch):
    """``FullFilmBatch.evaluate`` refuses (NaN) every curve whose first bin is < -0.5."""
    orig = B.FullFilmBatch.evaluate

    def evaluate(self, x, idx, start=None):
        r, st = orig(self, x, idx, start)
        r = r.copy()
        r[np.asarray(self.y)[np.asarray(idx), 0] < -0.5] = np.nan
        return r, st

    monkeypatch.setattr(B.FullFilmBatch, "evaluate", evaluate)


@pytest.mark.parametrize("model", ["eyring", "maxwell", "auto"])
def test_a_curve_the_model_refuses_does_not_sink_its_batch(field_set, monkeypatch, model):
    """Finding 1: a refused curve's NaN Jacobian used to kill the covariances of all."""
    curves, _, _ = field_set
    good = curves[0]
    sp, f = good
    bad = (sp, np.where((sp >= 0.3) & (sp < 0.6), -0.9, f))  # marker: first bin -0.9
    alone = R.invert_many([good], speed_kmh=80.0, normal_load=1200.0, model=model)[0]
    _refused_where_marked(monkeypatch)
    got = R.invert_many([bad, good], speed_kmh=80.0, normal_load=1200.0, model=model)
    if model == "auto":  # BL still fits it
        assert got[0].model == "bl" and got[0].rheology is not None
    else:
        assert got[0].model == "none" and got[0].rheology is None
        assert "fit failed" in got[0].reason, got[0].reason
    assert got[1].model == alone.model and got[1].values == alone.values
    assert got[1].errors == alone.errors


class _CollinearModel:
    """``r = exp(-(x0 + x1))`` at every point: two identical Jacobian columns, every
    step accepted, so that ``lambda`` shrinks until ``1 + lambda == 1`` and the damped
    normal matrix is exactly singular (row 0); row 1 is a plain linear problem.
    """

    n = 5

    def evaluate(self, x, idx, start=None):
        idx = np.asarray(idx)
        r = np.empty((idx.size, self.n))
        for j, i in enumerate(idx):
            r[j] = np.exp(-(x[j, 0] + x[j, 1])) if i == 0 else (
                x[j, 0] - np.arange(self.n) + 2.0 * x[j, 1] * np.arange(self.n))
        return r, (r.ravel(),) * 5

    def jacobian(self, x, idx, state, upper):
        idx = np.asarray(idx)
        j = np.empty((idx.size, self.n, 2))
        for q, i in enumerate(idx):
            if i == 0:
                j[q] = -np.exp(-(x[q, 0] + x[q, 1]))
            else:
                j[q, :, 0], j[q, :, 1] = 1.0, 2.0 * np.arange(self.n)
        return j


def test_a_singular_normal_matrix_is_a_refused_step_not_an_exception():
    """Finding 2: ``np.linalg.solve`` raised ``Singular matrix`` out of the stage."""
    lower, upper = np.array([-1e3, -1e3]), np.array([1e3, 1e3])
    x0 = np.array([[0.0, 0.0], [3.0, 1.0]])
    x, jac, res, conv = B.levenberg_marquardt(_CollinearModel(), x0, lower, upper)
    xs, _, rs, cs = B.levenberg_marquardt(_CollinearModel(), x0[1:], lower, upper,
                                          rows=np.array([1]))
    np.testing.assert_array_equal(x[1], xs[0])  # the other problem as if alone
    np.testing.assert_array_equal(res[1], rs[0])
    assert conv[1] == cs[0]
    assert np.all(np.isfinite(res[0])) and x[0].sum() > 30  # went downhill, then stopped


@pytest.mark.parametrize("slips", [[5.0], [2.0, 5.0], [1.0, 2.0, 3.0, 4.0]])
@pytest.mark.parametrize("model", ["eyring", "auto"])
def test_too_few_slip_bins_give_no_model_in_both_paths(model, slips):
    """Finding 4: a curve binned to fewer bins than a fit can identify was reported as
    fitted (SE ~1e-17, AICc inf); now ``model = none``, "only N distinct slip bins".
    """
    sp = np.repeat(slips, 1000 // len(slips))
    f = 0.02 + 0.005 * np.log(sp) + 1e-4 * np.random.default_rng(0).normal(size=sp.size)
    kw = dict(speed_kmh=80.0, normal_load=1200.0, model=model)
    one = R.invert_curve(sp, f, **kw)
    bulk = R.invert_many([(sp, f), (sp, f)], **kw)[0]
    n = len(slips)
    need = 5 if model == "eyring" else 4  # p + 2: Eyring 3, BL 2 parameters
    for r in (one, bulk):
        if n < need:
            assert r.model == "none" and r.rheology is None, (r.model, r.reason)
            assert f"only {n} distinct slip bin" in r.reason
        else:  # auto, 4 bins: BL (2 parameters) only, Eyring refused
            assert r.model == "bl" and np.isfinite(r.aicc), r.reason
            assert r.criteria["eyring"]["admissible"] is False


def _short_curves(field_set):
    curves, _, _ = field_set
    return [(sp[::step], f[::step]) for sp, f in curves[:9] for step in (13, 29)]


def test_short_curves_give_the_same_bits_alone_in_a_batch_and_on_a_mapper(field_set):
    """Finding 5: padding to the longest curve of a part changed the einsum sums."""
    curves, _, _ = field_set
    short = _short_curves(field_set)
    kw = dict(speed_kmh=80.0, normal_load=1200.0, model="auto")
    together = R.invert_many([*short, curves[0]], **kw)
    mapper, _ = _serial_mapper()
    mapped = R.invert_many([*short, curves[0]], mapper=mapper, **kw)
    for i, c in enumerate(short):
        alone = R.invert_many([c], **kw)[0]
        for b in (together[i], mapped[i]):
            assert (alone.model, alone.reason) == (b.model, b.reason)
            assert alone.values == b.values and alone.errors == b.errors
            assert alone.bic == b.bic or (np.isnan(alone.bic) and np.isnan(b.bic))


def test_no_app_h_table_unless_a_curve_gets_a_maxwell_fit(field_set, monkeypatch):
    """Finding 7: with a mapper the parent built the App. H table under auto always."""
    curves, bulk, _ = field_set
    eyring_only = [c for c, b in zip(curves, bulk, strict=True)
                   if "maxwell not tried" in b.reason]
    assert len(eyring_only) >= 4
    calls = []
    orig = viscoelastic._eyring_table
    monkeypatch.setattr(viscoelastic, "_eyring_table",
                        lambda: calls.append(1) or orig())
    mapper, _ = _serial_mapper()
    R.invert_many(eyring_only, speed_kmh=80.0, normal_load=1200.0, model="auto",
                  mapper=mapper)
    assert calls == []


def test_parts_are_a_multiple_of_the_worker_count():
    """Finding 7: ``max(2, K // 64)`` parts whatever the number of workers."""
    for k, workers, want in ((10, None, 2), (10, 3, 3), (200, None, 3), (200, 2, 4),
                             (1000, 4, 16), (1000, 6, 18), (2, 4, 2)):
        assert I._part_count(k, workers) == want, (k, workers)


def test_parts_on_a_mapper_with_workers_give_the_one_batch_answers(field_set):
    curves, bulk, _ = field_set
    mapper, tasks = _serial_mapper(workers=3)
    parts = R.invert_many(curves, speed_kmh=80.0, normal_load=1200.0, model="auto",
                          mapper=mapper)
    assert tasks[0] == 3 and all(t % 3 == 0 or t < 3 for t in tasks)
    for a, b in zip(bulk, parts, strict=True):
        assert (a.model, a.reason, a.status) == (b.model, b.reason, b.status)
        assert a.values == b.values and a.errors == b.errors


def test_a_curve_of_non_numbers_gives_a_none_row():
    """Finding 8: ``prepare_curve``'s ValueError escaped from ``invert_many``."""
    sp = np.linspace(0.3, 10.0, 50)
    good = (sp, 0.05 * np.tanh(sp))
    got = R.invert_many([("ab", "cd"), good], speed_kmh=80.0, normal_load=1200.0,
                        model="bl")
    assert got[0].model == "none" and "curve not readable" in got[0].message
    assert got[1].model == "bl"


def test_a_singular_bl_batch_is_fitted_curve_by_curve(monkeypatch):
    """Finding 2, BL side: ``lsq.batched_least_squares`` raises on a singular matrix;
    the batch is then fitted curve by curve, the curve that raises alone gets none.
    """
    sp = np.linspace(0.3, 10.0, 200)
    curves = [(sp, a * np.tanh(sp / b)) for a, b in ((0.05, 1.0), (1.2, 2.0), (0.2, 0.5))]
    plain = R.invert_many(curves, speed_kmh=80.0, normal_load=1200.0, model="bl")
    orig = I.batched_least_squares

    def raising(fun, x0, lower, upper, **kw):
        if np.any(x0[:, 0] > 1.0):  # the 1.2 plateau: as if its matrix were singular
            raise np.linalg.LinAlgError("Singular matrix")
        return orig(fun, x0, lower, upper, **kw)

    monkeypatch.setattr(I, "batched_least_squares", raising)
    got = R.invert_many(curves, speed_kmh=80.0, normal_load=1200.0, model="bl")
    assert got[1].model == "none" and "bl fit failed" in got[1].reason
    for i in (0, 2):
        assert got[i].model == "bl" and got[i].values == plain[i].values
        assert got[i].errors == plain[i].errors


def test_damped_steps_flag_a_singular_matrix_and_keep_the_others():
    # the step solver both LM loops share (lsq.batched_least_squares and the rheology
    # batch): an exactly singular damped matrix is flagged (a refused step) instead of
    # raising LinAlgError out of the whole batch; a problem with collinear parameters
    # (only x0 + x1 matters) still fits beside a regular one
    from trispec.pipeline.lsq import batched_least_squares, damped_steps

    t = np.linspace(0.0, 1.0, 12)

    def residual(x, idx):
        out = np.empty((len(idx), len(t)))
        for r, k in enumerate(idx):     # two problems: a loop over problems, not samples
            if k == 0:
                out[r] = (x[r, 0] + x[r, 1]) * t - 2.0 * t
            else:
                out[r] = x[r, 0] * t + x[r, 1] - (3.0 * t + 1.0)
        return out

    x, jac, r, conv = batched_least_squares(residual, np.array([[0.3, 0.2], [0.0, 0.0]]),
                                            np.array([-10.0, -10.0]), np.array([10.0, 10.0]))
    assert np.allclose(x[1], [3.0, 1.0], atol=1e-6)          # the regular one is solved
    assert abs(x[0, 0] + x[0, 1] - 2.0) < 1e-6                # the singular one fits too
    m = np.array([[[1.0, 1.0], [1.0, 1.0]], [[2.0, 0.0], [0.0, 1.0]]])
    step, singular = damped_steps(m, np.array([[1.0, 1.0], [2.0, 1.0]]))
    assert singular.tolist() == [True, False] and np.allclose(step, [[0, 0], [1, 1]])
