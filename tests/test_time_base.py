"""The time base of a counter log is decided from the data (issue 11, item 1).

Synthetic 200 Hz wheel counts of a known speed profile, written by four recorders:
exact stamps of irregular samples, a regular clock read late to the millisecond, a
regular clock with stamp error, a clean logger.  The decision must fit each, and the
speed differentiated under the chosen time base must be the true one.
"""

from __future__ import annotations

import numpy as np
import pytest

from trispec.pipeline.config import Config
from trispec.pipeline.diagnose import run_warnings
from trispec.pipeline.sync import (
    count_timing_residual,
    decide_time_base,
    stamp_resolution_ns,
)

M_PER_PULSE = np.pi * 0.1 / 1024          # measuring wheel, 1024 pulses a revolution
T0_NS = 1_225_836_000 * 10**9             # 2008-11-04 UTC
V0, DV, P = 22.2, 0.12 * 22.2, 6.0        # m/s: a slip-like sweep every 6 s


def revolutions_pulses(t):
    """Exact pulse count at times t [s] of v(t) = V0 + DV sin(2 pi t / P)."""
    return (V0 * t - DV * P / (2 * np.pi) * (np.cos(2 * np.pi * t / P) - 1)) / M_PER_PULSE


def speed(t):
    return V0 + DV * np.sin(2 * np.pi * t / P)


def recorder(kind, seed=0, n=200 * 40, period=4.9993e-3):
    """(stamps_ns, counts, true sample times) of one recorder kind."""
    rng = np.random.default_rng(seed)
    nominal = np.arange(n) * period
    if kind == "sampling":          # USB polling: irregular samples, exact stamps
        t_true = nominal + np.clip(rng.normal(0, 0.5e-3, n), -0.45 * period, 0.45 * period)
        us = np.rint(t_true * 1e6).astype(np.int64)
    elif kind == "millisecond":     # regular clock read up to 1 ms late, ms stamps
        t_true = nominal
        us = ((np.rint(nominal * 1e6).astype(np.int64) + rng.integers(0, 1000, n))
              // 1000) * 1000
    elif kind == "stamp_jitter":    # regular clock, +-200 us error in each stamp
        t_true = nominal
        us = np.rint(nominal * 1e6).astype(np.int64) + rng.integers(-200, 201, n)
    elif kind == "clean":
        t_true = nominal
        us = np.rint(nominal * 1e6).astype(np.int64)
    else:
        raise ValueError(kind)
    counts = (np.floor(revolutions_pulses(t_true)).astype(np.int64) + 4_294_000_000) % 2**32
    return T0_NS + us * 1000, counts, t_true


def speed_error(t_ns, counts, t_true):
    """RMS of the speed from counts over the stamps (10-sample differences) [m/s]."""
    t = (t_ns - T0_NS) * 1e-9
    c = np.concatenate([[0], np.cumsum(np.mod(np.diff(counts), 2**32))]).astype(float)
    k = 10
    v = (c[k:] - c[:-k]) / (t[k:] - t[:-k]) * M_PER_PULSE
    mid = 0.5 * (t_true[k:] + t_true[:-k])
    return float(np.sqrt(np.mean((v - speed(mid)) ** 2)))


@pytest.mark.parametrize("kind, method", [("sampling", "as_written"),
                                          ("millisecond", "regularised"),
                                          ("stamp_jitter", "regularised")])
def test_each_recorder_gets_its_time_base(kind, method):
    t_ns, counts, t_true = recorder(kind)
    out, keep, tb = decide_time_base(t_ns, [counts], "counters.log")
    assert tb.method == method, tb.summary()
    assert tb.decided_by == "data"
    assert not tb.warnings(), tb.warnings()
    assert keep.all()                           # no good sample taken for an outlier
    # the chosen base gives the true speed to the quantisation of the count, the other
    # one is several times worse
    other = t_ns if method == "regularised" else decide_time_base(
        t_ns, [counts], "counters.log", window_s=0.5)[0]
    err, err_other = speed_error(out, counts, t_true), speed_error(other, counts, t_true)
    assert err < 0.02, err                      # 0.1 % of 80 km/h over 50 ms
    assert err_other > 3 * err, (err, err_other)


def test_evidence_is_recorded():
    t_ns, counts, _ = recorder("millisecond")
    _, _, tb = decide_time_base(t_ns, [counts], "tacho.log")
    d = tb.as_dict()
    assert d["resolution_us"] == 1000
    assert d["median_interval_ms"] == pytest.approx(5.0, abs=0.01)
    assert d["residual_raw_us"] > 10 * d["residual_regularised_us"]
    assert "tacho.log: regularised" in tb.summary()


def test_clean_stamps_stay_as_written():
    t_ns, counts, _ = recorder("clean", period=5e-3)
    out, keep, tb = decide_time_base(t_ns, [counts], "counters.log")
    assert np.array_equal(out, t_ns)
    assert tb.method == "as_written"


def test_mixed_log_is_decided_per_stretch():
    """A logger that switches (a reset mid-run, say) from late ms stamps to exact ones."""
    a_ns, a_c, a_t = recorder("millisecond", seed=1, n=4000)
    b_ns, b_c, b_t = recorder("sampling", seed=2, n=4000)
    shift = 4000 * 4.9993e-3 + 0.1                      # a 100 ms gap between the two
    b_ns = b_ns + int(round(shift * 1e9))
    b_c = (np.floor(revolutions_pulses(b_t + shift)).astype(np.int64) + 4_294_000_000) % 2**32
    t_ns, counts = np.concatenate([a_ns, b_ns]), np.concatenate([a_c, b_c])
    out, keep, tb = decide_time_base(t_ns, [counts], "counters.log")
    assert tb.method == "mixed", tb.summary()
    assert keep.all()
    assert speed_error(out[:4000], counts[:4000], a_t) < 0.02
    assert np.array_equal(out[4000:], t_ns[4000:])      # exact stamps kept


def test_override_and_config():
    t_ns, counts, _ = recorder("sampling")
    out, keep, tb = decide_time_base(t_ns, [counts], "counters.log", window_s=0)
    assert tb.decided_by == "override" and np.array_equal(out, t_ns)
    out, keep, tb = decide_time_base(t_ns, [counts], "counters.log", window_s=0.5)
    assert tb.method == "regularised" and not np.array_equal(out, t_ns)
    assert Config().stamp_window_s == "auto"
    assert Config(stamp_window_s=0.2).stamp_window_s == 0.2
    for bad in ("fast", -1.0, float("nan"), True):
        with pytest.raises(ValueError, match="stamp_window_s"):
            Config(stamp_window_s=bad)


def test_no_evidence_keeps_the_stamps():
    t_ns, _, _ = recorder("stamp_jitter", n=2000)
    counts = np.full(len(t_ns), 12345)                  # train standing
    out, keep, tb = decide_time_base(t_ns, [counts], "tacho.log")
    assert tb.decided_by == "no_evidence" and np.array_equal(out, t_ns)


def test_stamps_unlike_any_recorder_are_named():
    # millisecond stamps of irregular samples: wrong under both bases
    rng = np.random.default_rng(5)
    n = 8000
    t_true = np.arange(n) * 5e-3 + rng.normal(0, 0.7e-3, n)
    us = (np.rint(t_true * 1e6).astype(np.int64) // 1000) * 1000
    counts = np.floor(revolutions_pulses(t_true)).astype(np.int64)
    _, _, tb = decide_time_base(T0_NS + us * 1000, [counts], "counters.log")
    w = tb.warnings()
    assert w and all("counters.log" in x for x in w), w
    # stamps to 10 ms on a 5 ms log
    us = (np.arange(n) * 5000 // 10000) * 10000
    t = np.unique(T0_NS + us * 1000)
    _, _, tb = decide_time_base(t, [np.arange(len(t)) * 500], "tacho.log",
                             n_shared_stamps=n - len(t))
    assert tb.resolution_us == 10000
    assert any("50 % of the lines repeat" in x for x in tb.warnings()), tb.warnings()
    # a clean logger ticking on round 10 ms is not coarse: no warning
    _, _, tb = decide_time_base(t, [np.arange(len(t)) * 500], "tacho.log")
    assert tb.resolution_us == 10000 and not tb.warnings(), tb.warnings()
    assert stamp_resolution_ns(t) == 10_000_000


def test_timing_residual_is_the_stamp_error():
    t_ns, counts, t_true = recorder("stamp_jitter")
    e = count_timing_residual(t_ns, np.cumsum(np.r_[0, np.mod(np.diff(counts), 2**32)]))
    # stamp error uniform +-200 us: the residual d_i - (d_i-1 + d_i+1)/2 has sd 0.141 ms
    sd = np.nanstd(e)
    assert 1.2e-4 < sd < 1.6e-4, sd


def test_run_warning_names_reason_and_file():
    rows = [{"reject_reason": "not_monotonic"}] * 9 + [{"reject_reason": ""}] * 2
    w = run_warnings(rows)
    assert len(w) == 1 and "not_monotonic in 9 of 11 cycles" in w[0]
    assert "counters.log" in w[0]
    assert run_warnings(rows[:2]) == []                 # too few cycles to judge
    rows = [{"reject_reason": "incomplete"}] * 2 + [{"reject_reason": ""}]
    assert run_warnings(rows) == []                     # START and STOP cut cycles
    rows = [{"reject_reason": "data_gap;speed_unreliable"}] * 4 + [{"reject_reason": ""}] * 6
    w = run_warnings(rows)
    assert any("data_gap in 4 of 10" in x for x in w)
    assert any("speed_unreliable in 4 of 10" in x and "calibration.toml" in x for x in w)


def test_a_logger_that_changes_without_a_gap_is_decided_per_block():
    """Exact stamps of irregular samples for 20 s, then a steady clock read late to the
    millisecond, with no gap between: one steady stretch, two decisions.
    """
    a_ns, a_c, a_t = recorder("sampling", seed=3, n=4000)
    b_ns, b_c, b_t = recorder("millisecond", seed=4, n=4000)
    shift = 4000 * 4.9993e-3
    b_ns = b_ns + int(round(shift * 1e9))
    b_c = (np.floor(revolutions_pulses(b_t + shift)).astype(np.int64) + 4_294_000_000) % 2**32
    t_ns, counts = np.concatenate([a_ns, b_ns]), np.concatenate([a_c, b_c])
    t_true = np.concatenate([a_t, b_t + shift])
    out, keep, tb = decide_time_base(t_ns, [counts], "counters.log")
    assert tb.method == "mixed", tb.summary()
    assert speed_error(out, counts[keep], t_true[keep]) < 0.03


def test_single_late_stamps_among_exact_ones_are_dropped():
    """1 % of the stamps of a polling logger read 1-3 ms late: each would put a spike
    of several per cent into the speed; they are found and left out.
    """
    t_ns, counts, t_true = recorder("sampling", seed=6)
    rng = np.random.default_rng(9)
    late = rng.choice(np.arange(5, len(t_ns) - 5), len(t_ns) // 100, replace=False)
    bad = t_ns.copy()
    bad[late] += rng.integers(1_000_000, 3_000_000, len(late))
    order = np.argsort(bad, kind="stable")
    bad, counts, t_true = bad[order], counts[order], t_true[order]
    out, keep, tb = decide_time_base(bad, [counts], "counters.log")
    assert tb.method == "as_written"
    assert tb.n_outliers >= 0.9 * len(late)
    assert tb.n_outliers <= 1.2 * len(late)       # hardly a good sample lost
    assert speed_error(out, counts[keep], t_true[keep]) < 0.03
    assert speed_error(bad, counts, t_true) > 5 * speed_error(out, counts[keep], t_true[keep])
    assert any("samples dropped" in w for w in tb.warnings())


def test_polling_with_a_wide_spread_is_no_cause_for_alarm():
    rng = np.random.default_rng(2)
    n, period = 8000, 5e-3
    t_true = np.arange(n) * period + np.clip(rng.normal(0, 1.5e-3, n), -2.2e-3, 2.2e-3)
    us = np.rint(t_true * 1e6).astype(np.int64)
    counts = np.floor(revolutions_pulses(t_true)).astype(np.int64)
    out, keep, tb = decide_time_base(T0_NS + us * 1000, [counts], "counters.log")
    assert tb.method == "as_written" and keep.all()
    assert tb.jitter_us > 0.25 * 5000
    assert not tb.warnings(), tb.warnings()
