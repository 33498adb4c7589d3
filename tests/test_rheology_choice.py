"""Model choice (issue 14 item 1): criteria, bounds, identifiability, honest intervals.

Also holds :func:`field_noise_curves` (the simulator's force-channel noise through the
pipeline's force filter), which ``benchmarks/bench_rheology.py`` imports for its larger
coverage sample.
"""

import math

import numpy as np
import pytest
from scipy.signal import savgol_filter

from trispec.model.empirical import lognormal_traction
from trispec.pipeline import rheology as R
from trispec.pipeline.config import Config

WHEEL = R.measuring_contact(None, 1200.0)
LOW_ROW = (0.065, 0.83, 5.16)  # Table 5.5 "Low"
LOW_SPEED_KMH = 22.0 * 3.6  # section 7.2.2: 22 m/s (~80 km/h)
REF = R.LayerRheology.from_parameter_set("table_6_4_ref", inlet_temperature=10.0)
REF_VALUES = {  # Table 6.4 Ref
    "eyring_stress_pa": 18.5e6,
    "pressure_viscosity_index": 0.465,
    "temperature_viscosity_index": 2.0,
    "shear_modulus_pa": 45e6,
}


def field_noise_curves(cof_of_slip, n_curves, rng, speed_kmh=80.0, normal_load=1200.0,
                       slip_max_pct=15.0, half_s=3.0, diameter_m=0.1):
    """Traction halves with the simulator's field noise, filtered as the pipeline does.

    Parameters
    ----------
    cof_of_slip : callable
        ``slip_pct (m,) -> COF (n_curves, m)`` (the noise-free curves).
    n_curves : int
    rng : numpy.random.Generator
    speed_kmh, normal_load : float
    slip_max_pct, half_s : float
        The sweep 0 -> slip_max -> 0 in ``half_s`` seconds (half a 6 s cycle).
    diameter_m : float
        Measuring wheel (its rotation frequency carries a noise component).

    Returns
    -------
    slip_pct : numpy.ndarray
        ``(m,)`` at 200 Hz.
    cof : numpy.ndarray
        ``(n_curves, m)``.

    Notes
    -----
    The noise of ``simulator/run.py`` (vibration_noise) at 1 kHz on both force
    channels, wheel fully down: white ``N(0, 0.03 F_N)`` on Fx and ``N(0, 0.04 F_N)``
    on Fz, each plus a component of half that amplitude at the measuring-wheel
    rotation, and a slow +-5 % variation of Fz; then the pipeline's force filter
    (Savitzky-Golay, ``Config.force_window_s``, ``Config.force_polyorder``), COF =
    Fx / Fz, and the 200 Hz of the curve TSVs.  Spikes and zero drift are left out
    (the pipeline removes them before the curves: despike, Fx zero per cycle).
    """
    cfg = Config()
    fs = cfg.fs_hz
    t = np.arange(int(half_s * fs)) / fs
    slip = slip_max_pct * (1.0 - np.abs(2.0 * t / half_s - 1.0))
    grid = np.linspace(0.0, slip_max_pct, 301)
    fg = np.broadcast_to(np.asarray(cof_of_slip(grid[1:]), float), (n_curves, grid.size - 1))
    fg = np.concatenate([np.zeros((n_curves, 1)), fg], axis=1)
    pos = slip / slip_max_pct * 300.0
    i = np.minimum(pos.astype(int), 299)
    w = pos - i
    f = fg[:, i] * (1.0 - w) + fg[:, i + 1] * w  # shared abscissa: one gather
    rot = 2.0 * np.pi * (speed_kmh / 3.6) / (np.pi * diameter_m) * t
    shape = (n_curves, t.size)

    def phase():
        return rng.uniform(0.0, 2.0 * np.pi, (n_curves, 1))

    slow = rng.uniform(20, 60, (n_curves, 1))
    fz_true = normal_load * (1.0 + 0.05 * np.sin(2 * np.pi * t / slow + phase()))
    fx = f * fz_true
    fz = fz_true.copy()
    for arr, rel in ((fx, 0.03), (fz, 0.04)):
        sd = rel * normal_load
        arr += rng.normal(0.0, sd, shape) + 0.5 * sd * np.sin(rot + phase())
    n = int(round(cfg.force_window_s * fs)) | 1
    fx = savgol_filter(fx, n, cfg.force_polyorder, axis=1, mode="interp")
    fz = savgol_filter(fz, n, cfg.force_polyorder, axis=1, mode="interp")
    keep = slice(0, None, int(fs / 200))
    return slip[keep], (fx / fz)[:, keep]


def _coverage(results, truths, names):
    inside = total = 0
    for res, true in zip(results, truths, strict=True):
        for name, value in zip(names, true, strict=True):
            if res.status.get(name) == "at_bound" or name not in res.intervals:
                continue
            lo, hi = res.intervals[name]
            total += 1
            inside += lo <= value <= hi
    return inside, total


# ------------------------------------------------------------------ the Low curve


@pytest.fixture(scope="module")
def low_curve_auto():
    sp = np.linspace(0.05, 15.0, 300)
    f = lognormal_traction(sp, *LOW_ROW)
    return R.invert_many([(sp, f)], speed_kmh=LOW_SPEED_KMH, normal_load=1200.0, model="auto")[0]


def test_low_representative_curve_is_maxwell_eyring_with_table_6_4_ref(low_curve_auto):
    res = low_curve_auto
    assert res.model == "maxwell", res.reason
    # Table 6.4 Ref within the standard errors reported (|x - ref| <= 1.96 se, i.e.
    # inside the 95 % interval) for every fitted parameter
    for name, ref in REF_VALUES.items():
        lo, hi = res.intervals[name]
        assert lo <= ref <= hi, (name, res.values[name], lo, hi)
    # and G' is identified by the curve (its interval excludes the Eyring limit)
    assert res.status["shear_modulus_pa"] == "fitted"
    assert res.intervals["shear_modulus_pa"][1] < R.MAXWELL_MAX_SHEAR_MODULUS
    assert res.values["eyring_stress_pa"] == pytest.approx(18.5e6, rel=0.10)


def test_low_curve_choice_says_why_with_the_criteria_of_every_model(low_curve_auto):
    res = low_curve_auto
    crit = res.criteria
    assert set(crit) == {"bl", "eyring", "maxwell"}
    for c in crit.values():
        assert np.isfinite(c["bic"]) and np.isfinite(c["aicc"])
    # the Eyring fit runs tau_0 into its bound (the Newtonian limit): not chosen for that
    assert "eyring_stress_pa" in crit["eyring"]["at_bound"]
    assert crit["maxwell"]["admissible"] and not crit["eyring"]["admissible"]
    assert "eyring not chosen: eyring_stress_pa at bound" in res.reason
    assert "BIC" in res.reason and "AICc" in res.reason and "identified:" in res.reason
    d = res.to_dict()
    assert d["criteria"]["maxwell"]["bic"] == pytest.approx(res.bic)
    assert d["interval_95"]["shear_modulus_pa"][0] > 0
    # correlations come with the covariance (tau_0, z, S_0 trade off on one curve)
    assert abs(res.correlation["eyring_stress_pa/pressure_viscosity_index"]) > 0.9


def test_auto_never_returns_a_bound_while_another_model_fits_within_noise():
    rng = np.random.default_rng(7)
    layers = [
        R.LayerRheology.from_parameter_set(n, inlet_temperature=10.0)
        for n in ("table_6_3_l1", "table_6_3_l2", "table_6_4_ref", "table_6_2_h1")
    ]
    curves = []
    for r in layers:
        sp, f = field_noise_curves(lambda s, r=r: R.layer_cof(r, s, 80.0, WHEEL)[None, :], 2, rng)
        curves += [(sp, f[0]), (sp, f[1])]
    out = R.invert_many(curves, speed_kmh=80.0, normal_load=1200.0, model="auto")
    for res in out:
        crit = res.criteria
        chosen = crit[res.model]
        if chosen["at_bound"]:
            others = [k for k, c in crit.items() if k != res.model and c["admissible"]]
            assert not any(crit[k]["within_noise"] and not crit[k]["at_bound"] for k in others)
        assert res.model in ("bl", "eyring", "maxwell"), res.reason
    # the BL layer (Table 6.2 H1) is BL, the Eyring layers are not BL
    assert [r.model for r in out[6:]] == ["bl", "bl"], [r.reason for r in out[6:]]
    assert all(r.model != "bl" for r in out[:6])


def test_identifiability_comes_from_the_data_not_from_the_model():
    # the same Maxwell-Eyring fit of the same noisy curve of one layer: G' (which shows
    # in the rise at small slip) identified from the whole curve, not from its part
    # above 6 % slip (its interval there reaches the Eyring limit)
    sp = np.linspace(0.05, 15.0, 300)
    sp = np.concatenate([sp, sp[::-1]])
    rng = np.random.default_rng(3)
    f = R.layer_cof(REF, sp, 80.0, WHEEL) + rng.normal(0, 0.002, sp.size)
    a, b = R.invert_many(
        [(sp, f), (sp, np.where(sp >= 6.0, f, np.nan))], speed_kmh=80.0, normal_load=1200.0,
        model="maxwell", min_slip_pct=0.05,
    )
    assert a.status["shear_modulus_pa"] == "fitted", a.intervals
    assert b.status["shear_modulus_pa"] != "fitted", b.intervals
    assert a.intervals["shear_modulus_pa"][0] <= 45e6 <= a.intervals["shear_modulus_pa"][1]


# ------------------------------------------------------------------ coverage


def _eyring_truths(rng, n):
    return np.column_stack([
        rng.uniform(8e6, 16e6, n), rng.uniform(0.43, 0.48, n), rng.uniform(1.0, 2.5, n)
    ])


def test_95_percent_intervals_cover_the_truth_on_field_noise_eyring():
    rng = np.random.default_rng(2024)
    n = 48
    p = _eyring_truths(rng, n)
    sp, f = field_noise_curves(
        lambda s: R.ehl_cof(s[None, :], 80.0, WHEEL, p[:, :1], 0.6, p[:, 1:2], p[:, 2:3], 10.0),
        n, rng,
    )
    out = R.invert_many([(sp, fi) for fi in f], speed_kmh=80.0, normal_load=1200.0,
                        model="eyring")
    truths = [(a, b, c) for a, b, c in p]
    inside, total = _coverage(
        out, truths, ("eyring_stress_pa", "pressure_viscosity_index", "temperature_viscosity_index")
    )
    assert total >= 0.9 * 3 * n
    assert inside >= 0.90 * total, (inside, total)


def test_95_percent_intervals_cover_the_truth_on_field_noise_maxwell():
    rng = np.random.default_rng(45)
    n = 40
    tau = rng.uniform(15e6, 22e6, n)
    z = rng.uniform(0.44, 0.48, n)
    s0 = rng.uniform(1.6, 2.4, n)
    g = rng.uniform(30e6, 60e6, n)
    sp, f = field_noise_curves(
        lambda s: R.ehl_cof(s[None, :], 80.0, WHEEL, tau[:, None], 0.6, z[:, None],
                            s0[:, None], 10.0, g[:, None]),
        n, rng,
    )
    out = R.invert_many([(sp, fi) for fi in f], speed_kmh=80.0, normal_load=1200.0,
                        model="maxwell")
    truths = list(zip(tau, z, s0, g, strict=True))
    inside, total = _coverage(out, truths, tuple(REF_VALUES))
    assert total >= 0.9 * 4 * n
    assert inside >= 0.90 * total, (inside, total)
    assert math.isfinite(out[0].aicc)
