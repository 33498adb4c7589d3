"""Thesis 5.4.7 end to end: a campaign recorded (by the simulator) from the five
classes of Table 5.5 gives the five representative curves back through the pipeline.

Nights as in the thesis: High 1 and High 2 in the first three (September) nights,
High 3, Medium and Low in the October/November nights.  Two recordings: seed 55
puts a third of High 3 below the class limit 0.15, where it made a second summit
in the medium class (a sixth curve, "Medium 1", before the normality test of
step 3 in trispec.pipeline.representative); seed 33 has a September night whose
two families' spread brought it within reach of the later nights (all nights one
group, before the rank-based night separation).
"""

from __future__ import annotations

import pandas as pd
import pytest

from trispec.process import process_campaign as run_campaign
from trispec.simulator import NightSpec, Realities, SimConfig, simulate_campaign

TABLE_5_5 = {"High 1": (0.37, 0.98, 7.58), "High 2": (0.30, 1.03, 4.98),
             "High 3": (0.18, 1.28, 6.19), "Medium": (0.11, 1.05, 5.94),
             "Low": (0.065, 0.83, 5.16)}


@pytest.fixture(scope="module", params=[55, 33])
def representative(request, tmp_path_factory):
    root = tmp_path_factory.mktemp("rep")
    early = ("High 1", "High 2")
    late = ("High 3", "Medium", "Low")
    nights = tuple(
        [NightSpec(n, t, runs=1, classes=early) for n, t in
         (("2008-09-16_zeeuwselijn", "zeeuwselijn"), ("2008-09-17_hoekselijn", "hoekselijn"),
          ("2008-09-23_zeeuwselijn", "zeeuwselijn"))]
        + [NightSpec(n, t, runs=1, classes=late) for n, t in
           (("2008-10-14_utrecht", "utrecht_arnhem"), ("2008-10-21_utrecht", "utrecht_arnhem"),
            ("2008-11-04_hoekselijn", "hoekselijn"), ("2008-11-12_zeeuwselijn", "zeeuwselijn"))])
    realities = Realities.none().replace(vibration_noise=True, spikes=True, zero_drift=True,
                                         time_jitter=True, dgps_fallback=True)
    cfg = SimConfig(seed=request.param, nights=nights, run_duration_s=720.0, realities=realities,
                    video=False)
    sim = simulate_campaign(root / "sim", cfg)
    out = root / "out"
    run_campaign(sim.campaign_dir, out, skip={"pictures", "clips", "mcap", "report", "rheology"})
    return pd.read_csv(out / "representative_fits.csv")


def _within(row, abc):
    a, b, c = abc
    return (abs(row["a"] - a) <= row["a_spread"] and abs(row["b"] - b) <= row["b_spread"]
            and abs(row["c"] - c) <= row["c_spread"])


def test_five_classes_come_back_within_their_spread(representative):
    """Exactly five representative curves, each within its spread of its class."""
    fits = representative.set_index("representative")
    assert list(fits.index) == ["High 1", "High 2", "High 3", "Medium", "Low"]
    for name, abc in TABLE_5_5.items():
        assert _within(fits.loc[name], abc), (name, fits.loc[name, ["a", "b", "c"]])
    # and not within the spread of any other class
    for name, row in fits.iterrows():
        assert [k for k, abc in TABLE_5_5.items() if _within(row, abc)] == [name]


def test_high_1_and_2_belong_to_the_september_nights(representative):
    fits = representative.set_index("representative")
    for name in ("High 1", "High 2"):
        assert all(n.startswith("2008-09") for n in fits.loc[name, "nights"].split(";"))
    assert not any(n.startswith("2008-09") for n in fits.loc["High 3", "nights"].split(";"))
