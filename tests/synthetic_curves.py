"""Synthetic traction halves drawn from Eq. 5.2 for the fit, statistics and benchmarks.

Not a test module (no ``test_`` prefix): imported by tests/test_fit*.py,
tests/test_representative*.py and benchmarks/bench_fit.py.

The five classes are those of thesis Table 5.5 (a, b, c) with the per-curve spread
of ``a`` from the ± column of Table 5.4 (maximum COF).  Spreads of ``b`` and ``c``
are not published; 0.08 and 8 % are used.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from trispec.model.empirical import lognormal_traction

# Thesis Table 5.5 (a, b, c) and Table 5.4 "Maximum COF" spread (± value).
TABLE_5_5 = {
    "High 1": (0.37, 0.98, 7.58),
    "High 2": (0.30, 1.03, 4.98),
    "High 3": (0.18, 1.28, 6.19),
    "Medium": (0.11, 1.05, 5.94),
    "Low": (0.065, 0.83, 5.16),
}
SPREAD_A = {"High 1": 0.053, "High 2": 0.038, "High 3": 0.031, "Medium": 0.024,
            "Low": 0.018}
SPREAD_B = 0.08
SPREAD_C_REL = 0.08


def draw_parameters(rng, classes, spread=True):
    """Per-curve (a, b, c) arrays for a sequence of class names."""
    classes = list(classes)
    base = np.array([TABLE_5_5[k] for k in classes])
    if not spread:
        return base[:, 0].copy(), base[:, 1].copy(), base[:, 2].copy()
    sa = np.array([SPREAD_A[k] for k in classes])
    a = base[:, 0] + sa * rng.standard_normal(len(classes))
    # a normal truncated at 0.2 times the class's a (at least 2.9 standard
    # deviations out): values below are drawn anew.  Clipping them would pile
    # identical curves into a spike, and a cut close to the mean leaves a sharp
    # edge; either is a family of its own to a density estimate.
    low = a < 0.2 * base[:, 0]
    while low.any():
        a[low] = base[low, 0] + sa[low] * rng.standard_normal(int(low.sum()))
        low = a < 0.2 * base[:, 0]
    b = base[:, 1] + SPREAD_B * rng.standard_normal(len(classes))
    c = base[:, 2] * (1 + SPREAD_C_REL * rng.standard_normal(len(classes)))
    return a, b, c


def traction_halves(rng, a, b, c, *, noise=(0.01, 0.02), points=(200, 3000),
                    slip_max=(15.0, 20.0), hysteresis=0.04, rho=0.5, offset=0.005):
    """Noisy traction halves (rising then falling branch) for parameter arrays.

    Slip ramps linearly in time from 0 to ``slip_max`` and back; the rising branch
    carries ``(1 + h/2) f``, the falling ``(1 - h/2) f`` (a slight hysteresis with
    the Eq. 5.2 curve as its mean); the noise is AR(1) with coefficient ``rho`` and
    a per-curve standard deviation drawn from ``noise``; a constant offset
    of up to ±``offset`` mimics the charge-amplifier drift.

    Returns lists of slip [%] and COF arrays, and the per-curve slip maxima.
    """
    slips, cofs, smax = [], [], []
    for ai, bi, ci in zip(np.atleast_1d(a), np.atleast_1d(b), np.atleast_1d(c), strict=True):
        n = int(rng.integers(points[0], points[1] + 1))
        sm = rng.uniform(*slip_max)
        half = n // 2
        up = np.linspace(0.0, sm, half, endpoint=False)
        down = np.linspace(sm, 0.0, n - half)
        s = np.concatenate([up, down])
        f = lognormal_traction(s, ai, bi, ci)
        f[:half] *= 1 + hysteresis / 2
        f[half:] *= 1 - hysteresis / 2
        sigma = rng.uniform(*noise)
        w = rng.standard_normal(n)
        w[0] /= np.sqrt(1 - rho * rho)          # stationary start
        e = lfilter([np.sqrt(1 - rho * rho)], [1.0, -rho], w)
        f = f + sigma * e + rng.uniform(-offset, offset)
        slips.append(s)
        cofs.append(f)
        smax.append(sm)
    return slips, cofs, np.array(smax)


# Night plan of a simulated autumn campaign: the first nights carry High 1 and
# High 2 (thesis Fig. 5.25: almost only high friction in September), the later
# ones High 3, Medium and Low.
CAMPAIGN_PLAN = (
    ("2008-09-16_zeeuwselijn", {"High 1": 0.6, "High 2": 0.4}),
    ("2008-09-17_hoekselijn", {"High 1": 0.6, "High 2": 0.4}),
    ("2008-09-23_zeeuwselijn", {"High 1": 0.6, "High 2": 0.4}),
    ("2008-10-14_utrecht-zwolle", {"High 3": 0.3, "Medium": 0.45, "Low": 0.25}),
    ("2008-10-21_utrecht-zwolle", {"High 3": 0.3, "Medium": 0.45, "Low": 0.25}),
    ("2008-11-04_hoekselijn", {"High 3": 0.3, "Medium": 0.45, "Low": 0.25}),
    ("2008-11-12_zeeuwselijn", {"High 3": 0.3, "Medium": 0.45, "Low": 0.25}),
)


def simulated_classifier(rng, per_night=300, plan=CAMPAIGN_PLAN, points=(200, 1200)):
    """Simulate a campaign's classifier table and the generating class of each row.

    The table holds the contract B.1 columns the statistics use, from fitted
    synthetic curves.

    ``cof_half_slip`` is the generating curve at half the slip maximum plus a
    measurement error of 0.005; the class follows Table 5.3 from it.
    """
    import pandas as pd

    from trispec.pipeline.fit import fit_traction_curves
    from trispec.pipeline.keypoints import key_points
    from trispec.pipeline.stats import classify_cof

    nights, truth = [], []
    for night, mix in plan:
        names = list(mix)
        truth += list(rng.choice(names, per_night, p=[mix[k] for k in names]))
        nights += [night] * per_night
    a, b, c = draw_parameters(rng, truth)
    slip, cof, smax = traction_halves(rng, a, b, c, points=points)
    fit = fit_traction_curves(slip, cof)
    kp = key_points(fit.fit_a, fit.fit_b, fit.fit_c, slip_max_pct=smax)
    half = lognormal_traction(smax / 2, a, b, c) + rng.normal(0, 0.005, smax.size)
    seq = np.arange(len(nights)) % per_night + 1
    df = pd.DataFrame({
        "curve_id": [f"{n}/run1/{s:04d}" for n, s in zip(nights, seq, strict=True)],
        "night": nights,
        "run": "run1",
        "slip_max_pct": smax,
        "cof_half_slip": half,
        "friction_class": classify_cof(half),
        "valid": True,
    })
    df = pd.concat([df, fit, kp], axis=1)
    return df, np.array(truth), (a, b, c)
