"""Fixes for what a third recorder written from the contract alone found (2026-12-16).

* slip ramps that are not straight (S-curve, exponential): the cycles were split into
  two "incomplete" halves, and their start and Fx zero read off the flank lines;
* the distance travelled followed the tacho's odometer, not the calibrated train pulses
  (format A.5: the odometer is a check), with no warning where the two disagree.
"""

from __future__ import annotations

import numpy as np
import pytest

from trispec.pipeline.config import Config
from trispec.pipeline.cycles import _pairs, find_excursions, middle_zero
from trispec.pipeline.sync import ODOMETER_TOLERANCE, _check_odometer

FS = 1000.0


def _ramp(x, shape):
    if shape == "linear":
        return x
    if shape == "cosine":
        return 0.5 - 0.5 * np.cos(np.pi * x)
    k = 3.0
    return (np.exp(k * x) - 1) / (np.exp(k) - 1)


def _programme(shape, step_s=1.5, amp=10.0, cycles=6, pause_s=1.0, seed=0):
    """Slip [%] on a 1 kHz grid: cycles of four steps with the given ramp shape, a
    rolling pause before, between and after them; the true starts and middles [samples].
    """
    n_step = int(step_s * FS)
    x = np.arange(n_step) / n_step
    up = amp * _ramp(x, shape)
    cycle = np.concatenate([up, up[::-1], -up, -up[::-1]])
    pause = np.zeros(int(pause_s * FS))
    parts, starts, middles, pos = [pause], [], [], len(pause)
    for _ in range(cycles):
        starts.append(pos)
        middles.append(pos + 2 * n_step)
        parts += [cycle, pause]
        pos += len(cycle) + len(pause)
    rng = np.random.default_rng(seed)
    slip = np.concatenate(parts) + rng.normal(0, 0.02, pos)
    return slip, np.array(starts), np.array(middles)


@pytest.mark.parametrize("shape", ["linear", "cosine", "exponential"])
@pytest.mark.parametrize("step_s", [1.0, 1.5, 2.0])
def test_bent_ramps_give_whole_cycles_at_their_zeros(shape, step_s):
    slip, starts, middles = _programme(shape, step_s)
    exc = find_excursions(slip, Config())
    pairs = _pairs(exc, FS, Config().slip_hysteresis_pct)
    assert len(pairs) == len(starts)
    assert all(p is not None and q is not None for p, q in pairs)
    got_start = np.array([p.zero_in for p, _ in pairs])
    got_mid = np.array([middle_zero(p, q) for p, q in pairs])
    # the line zeros of the bent flanks lay 0.15 (S-curve) to 0.3 step (e^3x) inside
    # the excursion: 0.2-0.6 s; now within a tenth of a step of the zero-slip start
    assert np.abs(got_start - starts).max() < 0.1 * step_s * FS, got_start - starts
    # the middle (where the Fx zero is read) within 1 % of a step
    assert np.abs(got_mid - middles).max() < 0.01 * step_s * FS, got_mid - middles


def test_straight_ramps_keep_their_line_zeros():
    """On straight flanks nothing moves: the zeros are the flank lines' (a few samples)."""
    slip, starts, middles = _programme("linear", 1.5)
    pairs = _pairs(find_excursions(slip, Config()), FS, Config().slip_hysteresis_pct)
    assert np.abs(np.array([p.zero_in for p, _ in pairs]) - starts).max() < 5
    assert np.abs(np.array([q.zero_out for _, q in pairs])
                  - (starts + 4 * 1500)).max() < 5


def test_two_cycles_are_not_joined_across_missing_excursions():
    """A traction excursion followed by the braking excursion of the next cycle (the two
    between them lost in a log gap) stays two incomplete halves, also with bent ramps.
    """
    slip, starts, _ = _programme("cosine", 1.5, cycles=2, pause_s=0.0)
    # the braking half of cycle 1 and the traction half of cycle 2 are in a gap
    a, b = starts[0] + 2 * 1500, starts[1] + 2 * 1500
    slip[a:b] = np.nan
    pairs = _pairs(find_excursions(slip, Config()), FS, Config().slip_hysteresis_pct)
    assert [(p is not None, q is not None) for p, q in pairs] == [(True, False),
                                                                   (False, True)]


def _odometer(scale, metres=3000.0):
    t = (np.arange(0, 150.0, 0.01) * 1e9).astype(np.int64)
    d = np.linspace(0, metres, len(t))
    return t, np.floor(d * scale), t, d       # whole metres, as a tacho unit counts


@pytest.mark.parametrize("scale, warned", [(1.015, True), (0.98, True), (1.004, False)])
def test_odometer_checked_against_the_pulses(scale, warned):
    out, notes = [], []
    _check_odometer(*_odometer(scale), out, notes)
    assert bool(out) == warned and not notes
    if warned:
        assert f"{(scale - 1) * 100:+.1f} %" in out[0] and "calibration.toml" in out[0]
    assert ODOMETER_TOLERANCE == 0.01


def test_short_runs_are_not_checked():
    out = []
    _check_odometer(*_odometer(1.05, metres=150.0), out, [])
    assert out == []


def test_distance_follows_the_train_pulses(tmp_path):
    """Through the whole pass: an odometer 1.5 % off its scale gives distances of the
    pulses and a warning (the simulator writes both consistent; the odometer column is
    rescaled here).
    """
    from click.testing import CliRunner
    import pandas as pd

    from trispec.cli import cli as main
    from trispec.simulator import Realities, SimConfig, simulate_campaign

    cfg = SimConfig.from_options(seed=5, nights=1, runs_per_night=1, duration_s=60.0,
                                 realities=Realities.none(), video=False)
    sim = simulate_campaign(tmp_path / "sim", cfg)
    camp = sim.campaign_dir
    ref = tmp_path / "ref"
    assert CliRunner().invoke(main, ["run", str(camp), "-o", str(ref), "-q", "--skip",
                                     "clips,pictures,mcap,report,rheology"]).exit_code == 0
    tacho = next(camp.rglob("tacho.log"))
    lines = tacho.read_text().splitlines(keepends=True)
    out_lines = []
    for line in lines:
        if line.startswith("#"):
            out_lines.append(line)
            continue
        f = line.rstrip("\r\n").split("\t")
        f[2] = f"{float(f[2]) * 1.015:.2f}"
        out_lines.append("\t".join(f) + line[len(line.rstrip("\r\n")):])
    tacho.write_text("".join(out_lines))
    bad = tmp_path / "bad"
    res = CliRunner().invoke(main, ["run", str(camp), "-o", str(bad), "-q", "--skip",
                                    "clips,pictures,mcap,report,rheology"])
    assert res.exit_code == 0, res.output
    a = pd.read_csv(ref / "classifier.csv")
    b = pd.read_csv(bad / "classifier.csv")
    assert len(a) == len(b) > 0
    np.testing.assert_allclose(b["distance_m"], a["distance_m"], rtol=1e-3)
    runs = pd.read_csv(bad / "runs.csv", keep_default_na=False)
    assert "+1.5 %" in runs["warnings"].iloc[0]


def _table(t_ns):
    from pathlib import Path

    from trispec.ingest.readers import BadLines, LogTable

    n = len(t_ns)
    return LogTable(Path("counters.log"), "counters", np.asarray(t_ns, np.int64),
                    {"wheel_pulses": np.arange(n), "cor_pulses": np.arange(n)},
                    np.arange(2, n + 2), n + 1, True, BadLines())


def test_a_clock_set_back_under_a_second_is_warned():
    """0.3 s back, the log going on from there: warned with its file and line; a lone
    early stamp or lines a few ms out of order are not a step.
    """
    from trispec.pipeline.clockjump import clock_step_warnings

    t = 1_225_836_000 * 10**9 + np.arange(4000) * 5_000_000
    stepped = t.copy()
    stepped[2000:] -= 300_000_000
    w = clock_step_warnings({"counters": _table(stepped)}, 1.0)
    assert len(w) == 1 and w[0].startswith("counters.log line 2002: the stamps step back "
                                           "by 0.300 s")
    lone = t.copy()
    lone[2000] -= 300_000_000
    swapped = t.copy()
    swapped[[2000, 2001]] = swapped[[2001, 2000]]
    for case in (lone, swapped, t):
        assert clock_step_warnings({"counters": _table(case)}, 1.0) == []
    # a jump back of more than min_clock_jump_s is the clock-jump refusal's, not this
    big = t.copy()
    big[2000:] -= 2_000_000_000
    assert clock_step_warnings({"counters": _table(big)}, 1.0) == []
