"""The robustness matrix (issue 11): campaigns from recorders we have not seen.

Every recorder setting the contract allows (``trispec.simulator.matrix.RECORDER_CASES``:
step_s 1.0/2.0 s, slip amplitude 5-20 %, 40-108 km/h, an adcs clock +-0.05 % off
nominal, GPS at 5 Hz, 900 N, millisecond stamps on some logs only, exact stamps of
irregular samples on some or all logs) and all of them together with every part-C
reality: recall of the truly valid cycles >= 0.98, no invalid cycle called valid,
``cof_half_slip`` error p95 <= 0.01, ``slip_max_pct`` error p95 <= 0.3 %, and the
reason given is the reason that applies.  (Each reality alone is
``tests/test_realities.py``.)  Short runs keep CI fast;
``benchmarks/bench_robustness.py`` runs the same matrix on longer ones.
"""

from __future__ import annotations

import json

import pandas as pd
import pytest
from click.testing import CliRunner

from trispec.cli import cli
from trispec.simulator import simulate_campaign
from trispec.simulator.matrix import RECORDER_CASES, robustness_config
from truth_compare import match, metrics

SKIP = "pictures,clips,mcap,report,rheology"


def _process(tmp_path, cfg, *extra):
    sim = simulate_campaign(tmp_path / "sim", cfg)
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["run", str(sim.campaign_dir), "-o", str(out), "-q",
                                   "--skip", SKIP, *extra])
    return sim, out, res


def _assert_accurate(fig):
    assert fig["false_valid"] == 0, fig
    assert fig["found_valid_fraction"] >= 0.98, fig
    assert fig["cof_err_p95"] <= 0.01, fig
    assert fig["slip_err_p95"] <= 0.3, fig
    assert fig["wrong_reason"] == 0, fig["wrong_reason_rows"]


@pytest.mark.parametrize("case", sorted(RECORDER_CASES))
def test_each_recorder_setting(tmp_path, case):
    sim, out, res = _process(tmp_path, robustness_config(f"recorder:{case}", duration_s=60.0))
    assert res.exit_code == 0, res.output
    fig = metrics(match(out / "classifier.csv", sim.truth_dir))
    assert fig["n_expected_valid"] >= 5, fig
    _assert_accurate(fig)
    # a recorder inside the contract is no cause for alarm
    assert "WARNING" not in res.output, res.output


@pytest.mark.slow
def test_everything_together(tmp_path):
    """Every reality on, two runs with opposite extremes of the recorder settings."""
    sim, out, res = _process(tmp_path, robustness_config("everything", duration_s=100.0))
    assert res.exit_code == 0, res.output
    fig = metrics(match(out / "classifier.csv", sim.truth_dir))
    assert fig["n_expected_valid"] >= 10, fig
    _assert_accurate(fig)


def test_time_base_decision_is_recorded_per_log(tmp_path):
    """Counters with exact stamps of irregular samples, tacho stamped late to the ms:
    the first kept as written, the second regularised, with the evidence in runs.csv,
    provenance.json; the truth says which was which.
    """
    import dataclasses

    cfg = robustness_config("recorder:sampling counters, stamp-jitter tacho", duration_s=40.0)
    night = dataclasses.replace(cfg.nights[0], millisecond_logs={0: ("tacho.log",)})
    sim, out, res = _process(tmp_path, dataclasses.replace(cfg, nights=(night,)))
    assert res.exit_code == 0, res.output
    truth = pd.read_csv(sim.truth_dir / "runs.csv").iloc[0]
    assert truth["stamps_counters"] == "sampling_jitter" and bool(truth["ms_tacho"])
    runs = pd.read_csv(out / "runs.csv", dtype=str).fillna("")
    assert "counters.log: as_written by data" in runs["time_base"].iloc[0]
    assert "tacho.log: regularised by data" in runs["time_base"].iloc[0]
    prov = json.loads((out / "provenance.json").read_text())
    tb = prov["runs"][0]["time_base"]
    assert tb["tacho.log"]["resolution_us"] == 1000
    assert tb["counters.log"]["resolution_us"] == 1
    assert tb["counters.log"]["residual_raw_us"] < tb["counters.log"]["residual_regularised_us"]
    assert prov["config"]["stamp_window_s"] == "auto"


def test_a_run_that_looks_wrong_says_so(tmp_path):
    """The fixed regularisation of before (``stamp_window_s = 0.5``) forced onto exact
    stamps of irregular samples loses 70 % of the curves as not_monotonic (issue 11):
    the console, runs.csv and the report must say so and name the file; the
    data-decided time base keeps them.
    """
    cfg = robustness_config("recorder:sampling jitter: every log", duration_s=60.0, seed=3)
    conf = tmp_path / "fixed.toml"
    conf.write_text("stamp_window_s = 0.5\n")
    sim, out, res = _process(tmp_path, cfg, "--config", str(conf))
    auto = CliRunner().invoke(cli, ["run", str(sim.campaign_dir), "-o", str(tmp_path / "auto"),
                                    "-q", "--skip", SKIP])
    assert auto.exit_code == 0 and "WARNING" not in auto.output, auto.output
    fig_fixed = metrics(match(out / "classifier.csv", sim.truth_dir))
    fig_auto = metrics(match(tmp_path / "auto" / "classifier.csv", sim.truth_dir))
    _assert_accurate(fig_auto)
    assert fig_fixed["found_valid_fraction"] < 0.7, fig_fixed
    runs = pd.read_csv(out / "runs.csv", dtype=str).fillna("")
    warn = runs["warnings"].iloc[0]
    assert "not_monotonic in" in warn and "counters.log" in warn, warn
    # the time base says the override contradicts the data
    assert "override contradicts the data" in warn, warn
    assert "WARNING" in res.output and "not_monotonic" in res.output
    assert "regularised by override" in runs["time_base"].iloc[0]


def test_stamps_unlike_any_recorder_warn_everywhere(tmp_path):
    """Millisecond stamps of irregularly timed samples: no time base recovers the timing;
    the console, runs.csv, provenance.json and the report name the log.
    """
    import dataclasses

    cfg = robustness_config("recorder:sampling jitter: every log", duration_s=40.0)
    night = dataclasses.replace(cfg.nights[0], millisecond_logs={0: ("counters.log",)})
    sim, out, res = _process(tmp_path, dataclasses.replace(cfg, nights=(night,)))
    assert res.exit_code == 0, res.output
    assert "WARNING" in res.output and "counters.log" in res.output, res.output
    runs = pd.read_csv(out / "runs.csv", dtype=str).fillna("")
    assert "counters.log" in runs["warnings"].iloc[0]
    prov = json.loads((out / "provenance.json").read_text())
    assert any("counters.log" in w for w in prov["runs"][0]["warnings"])
    rep = CliRunner().invoke(cli, ["run", str(sim.campaign_dir), "-o", str(out), "-q",
                                   "--skip", "pictures,clips,mcap,rheology"])
    assert rep.exit_code == 0, rep.output
    html = (out / "report" / "index.html").read_text()
    assert "Warnings: runs that look wrong" in html and "counters.log" in html
