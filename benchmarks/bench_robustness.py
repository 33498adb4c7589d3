"""The robustness matrix on longer runs: reality / recorder setting -> accuracy.

For every case of :func:`trispec.simulator.matrix.case_names` (each part-C reality
alone, each recorder setting alone over the physical realities, everything together)
simulate a campaign, run ``trispec-process run`` on it and compare with the truth:
recall of the truly valid cycles, invalid cycles called valid, p95 of the
``cof_half_slip`` and ``slip_max_pct`` errors, cycles given the wrong reason, and the
time base the pipeline chose for counters.log / tacho.log.  As a baseline measured in
the same run, the sampling-jitter cases are also processed with the fixed
regularisation of before (``stamp_window_s = 0.5``).

Usage: ``python benchmarks/bench_robustness.py [--duration-s 300] [--seed 3]
[--markdown]`` (``--markdown`` prints the table the README shows; ~3 min at 300 s).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
from click.testing import CliRunner

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from trispec.cli import cli  # noqa: E402
from trispec.simulator import simulate_campaign  # noqa: E402
from trispec.simulator.matrix import case_names, robustness_config  # noqa: E402
from truth_compare import match, metrics  # noqa: E402

SKIP = "pictures,clips,mcap,report,rheology"
BASELINE_CASES = ("reality:sampling_jitter", "recorder:sampling jitter: every log",
                  "recorder:sampling counters, stamp-jitter tacho")


def one(case: str, duration_s: float, seed: int, work: Path, config: str | None = None):
    d = Path(tempfile.mkdtemp(dir=work))
    sim = simulate_campaign(d / "sim", robustness_config(case, seed=seed,
                                                         duration_s=duration_s))
    args = ["run", str(sim.campaign_dir), "-o", str(d / "out"), "-q", "--skip", SKIP]
    if config:
        (d / "c.toml").write_text(config)
        args += ["--config", str(d / "c.toml")]
    t0 = time.perf_counter()
    res = CliRunner().invoke(cli, args)
    wall = time.perf_counter() - t0
    if res.exit_code != 0:
        raise SystemExit(f"{case}: run failed\n{res.output}")
    fig = metrics(match(d / "out" / "classifier.csv", sim.truth_dir))
    runs = pd.read_csv(d / "out" / "runs.csv", dtype=str).fillna("")
    methods = sorted({p.split(" (")[0] for tb in runs["time_base"] for p in tb.split(" | ")})
    return {
        "case": case + (" [stamp_window_s=0.5]" if config else ""),
        "valid": fig["n_expected_valid"],
        "recall": round(fig["found_valid_fraction"], 3),
        "false valid": fig["false_valid"],
        "COF err p95": round(fig["cof_err_p95"], 4),
        "slip err p95 [%]": round(fig["slip_err_p95"], 3),
        "wrong reason": fig["wrong_reason"],
        "warnings": int((runs["warnings"] != "").sum()),
        "time base": "; ".join(m.replace(" by data", "") for m in methods),
        "wall [s]": round(wall, 1),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration-s", type=float, default=300.0)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--cases", nargs="*", default=None)
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for case in a.cases or case_names():
            rows.append(one(case, a.duration_s, a.seed, Path(work)))
            print(rows[-1], flush=True, file=sys.stderr)
            if case in BASELINE_CASES:
                rows.append(one(case, a.duration_s, a.seed, Path(work),
                                "stamp_window_s = 0.5\n"))
                print(rows[-1], flush=True, file=sys.stderr)
    df = pd.DataFrame(rows)
    ok = ((df["recall"] >= 0.98) & (df["false valid"] == 0) & (df["COF err p95"] <= 0.01)
          & (df["slip err p95 [%]"] <= 0.3) & (df["wrong reason"] == 0))
    df.insert(1, "pass", ok.map({True: "yes", False: "NO"}))
    print(f"runs of {a.duration_s:g} s, seed {a.seed}; pass: recall >= 0.98, no false "
          "valid, COF err p95 <= 0.01, slip err p95 <= 0.3 %, reasons right")
    if a.markdown:
        cols = list(df.columns)
        print("| " + " | ".join(cols) + " |")
        print("| " + " | ".join("---" for _ in cols) + " |")
        for r in df.itertuples(index=False):
            print("| " + " | ".join(str(x) for x in r) + " |")
    else:
        print(df.to_string(index=False))
    base = df[df["case"].str.endswith("[stamp_window_s=0.5]")]
    for _, b in base.iterrows():
        auto = df[df["case"] == b["case"].replace(" [stamp_window_s=0.5]", "")].iloc[0]
        print(f"{auto['case']}: recall {auto['recall']} (auto) vs {b['recall']} (fixed 0.5 s), "
              f"slip err p95 {auto['slip err p95 [%]']} vs {b['slip err p95 [%]']} %")


if __name__ == "__main__":
    main()
