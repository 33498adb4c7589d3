"""Throughput and memory of ``trispec-process run`` on simulated recordings.

Prints, for a simulated 1 h run (all part-C realities on, no video):
- wall time of the whole run (read, sync, cycles, fit, outputs) and recorded hours per
  wall minute;
- wall time of reading the same logs with plain ``pyarrow.csv.read_csv`` in the same
  process (garbage lines off, see ``main``), and the ratio (pipeline / plain read);
- peak resident memory (separate processes) of a 1 h run, a 3 h run, and a campaign of
  three 1 h runs: memory is bounded by the run being processed, not the campaign.

Usage: ``python benchmarks/bench_run.py [--hours 1] [--long-hours 3] [--workdir DIR]``.
Simulating the 3 h run takes about a minute
and ~700 MB of disk.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.csv as pacsv

from trispec.simulator import Realities, SimConfig, simulate_campaign

FILES = {"adcs.log": 4, "counters.log": 3, "tacho.log": 3, "wissel.gpslog": 5,
         "1.log": 2, "2.log": 2, "3.log": 2}


def plain_read(run_dir: Path) -> int:
    """Read every log of a run with pyarrow.csv (tab separated, no checks)."""
    n = 0
    for name, ncol in FILES.items():
        p = run_dir / name
        if not p.exists():
            continue
        with open(p, "rb") as fh:
            first = fh.readline()
        skip = 1 if first.startswith(b"#") else 0
        tab = pacsv.read_csv(
            p,
            read_options=pacsv.ReadOptions(skip_rows=skip, column_names=[f"c{i}" for i in
                                                                         range(ncol)]),
            parse_options=pacsv.ParseOptions(delimiter="\t",
                                             invalid_row_handler=lambda r: "skip"),
            convert_options=pacsv.ConvertOptions(
                column_types={"c0": pa.string()}, strings_can_be_null=True))
        n += tab.num_rows
    return n


def simulate(root: Path, hours: float, runs: int, seed: int, garbage: bool = True) -> Path:
    realities = Realities.all().replace(garbage_line=garbage)
    cfg = SimConfig.from_options(seed=seed, nights=1, runs_per_night=runs,
                                 duration_s=hours * 3600.0, realities=realities, video=False)
    return simulate_campaign(root, cfg).campaign_dir


def peak_rss_of_run(campaign: Path, out: Path) -> tuple[float, float]:
    """(wall s, peak RSS MB) of ``run`` in a fresh process.

    The peak is the child's VmHWM: ``ru_maxrss`` would carry over the parent's peak
    across fork and exec (here the simulator's), which VmHWM does not.
    """
    code = (
        "import sys, time\n"
        "from trispec.process import process_campaign as run_campaign\n"
        "t=time.perf_counter(); run_campaign(sys.argv[1], sys.argv[2], skip={'rheology'})\n"
        "hwm=[l for l in open('/proc/self/status') if l.startswith('VmHWM')][0].split()[1]\n"
        "print(time.perf_counter()-t, int(hwm)/1024)\n")
    res = subprocess.run([sys.executable, "-c", code, str(campaign), str(out)],
                         capture_output=True, text=True, check=True)
    wall, rss = map(float, res.stdout.split()[-2:])
    return wall, rss


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--long-hours", type=float, default=3.0)
    ap.add_argument("--workdir", type=Path, default=None)
    args = ap.parse_args(argv)
    work = args.workdir or Path(tempfile.mkdtemp(prefix="bench_run_"))
    work.mkdir(parents=True, exist_ok=True)
    print(f"work dir: {work}")

    # plain pyarrow cannot read past a line of non-UTF-8 junk (its invalid-row handler
    # fails to decode it), so the throughput comparison runs without garbage lines;
    # every other part-C reality is on.
    camp1 = simulate(work / "h1", args.hours, 1, seed=101, garbage=False)
    run_dir = next(camp1.rglob("adcs.log")).parent
    size_mb = sum(p.stat().st_size for p in run_dir.iterdir() if p.is_file()) / 1e6

    t = time.perf_counter()
    rows = plain_read(run_dir)
    t_read = time.perf_counter() - t

    from trispec.process import process_campaign as run_campaign

    t = time.perf_counter()
    res = run_campaign(camp1, work / "out_h1", skip={"rheology"})
    t_run = time.perf_counter() - t
    n_cyc = sum(len(r.rows) for r in res.runs)
    # the campaign-level rheology inversion, timed on its own (it scales with the
    # number of low-friction curves, not with the recording time)
    import pandas as pd

    from trispec.ingest.calibration import load_calibration
    from trispec.pipeline.rheology import rheology_table, tsv_curve_loader
    from trispec.reports.classifier import read_classifier

    df = read_classifier(work / "out_h1" / "classifier.csv")
    t = time.perf_counter()
    rep = work / "out_h1" / "representative_fits.csv"
    rh = rheology_table(df, tsv_curve_loader(work / "out_h1"),
                        load_calibration(camp1 / "calibration.toml"),
                        representative_fits=pd.read_csv(rep) if rep.exists() else None)
    t_rh = time.perf_counter() - t
    n_rh = int((pd.Series(rh["kind"]) == "curve").sum()) if len(rh) else 0

    print(f"\n{args.hours:g} h run: {size_mb:.0f} MB of logs, {rows} lines, {n_cyc} cycles")
    print(f"  plain pyarrow read of the logs : {t_read:7.2f} s")
    print(f"  trispec-process run            : {t_run:7.2f} s  (all outputs but rheology)")
    print(f"  ratio run / plain read         : {t_run / t_read:7.1f}")
    print(f"  recorded hours per wall minute : {args.hours / (t_run / 60):7.2f}")
    print(f"  rheology stage                 : {t_rh:7.2f} s for {n_rh} low curves "
          f"({n_rh / t_rh if t_rh else 0:.1f} curves/s)")

    wall1, rss1 = peak_rss_of_run(camp1, work / "mem_h1")
    camp3 = simulate(work / "h3", args.long_hours, 1, seed=103)
    wall3, rss3 = peak_rss_of_run(camp3, work / "mem_h3")
    campx = simulate(work / "h1x3", args.hours, 3, seed=107)
    wallx, rssx = peak_rss_of_run(campx, work / "mem_h1x3")
    print("\npeak resident memory (fresh process each, all outputs but rheology):")
    print(f"  one {args.hours:g} h run          : {rss1:7.0f} MB  ({wall1:.1f} s)")
    print(f"  one {args.long_hours:g} h run          : {rss3:7.0f} MB  ({wall3:.1f} s)")
    print(f"  three {args.hours:g} h runs        : {rssx:7.0f} MB  ({wallx:.1f} s)")
    print(f"  ratio 3 runs / 1 run     : {rssx / rss1:7.2f}  (bounded by the run, "
          "not the campaign)")
    print(json.dumps({"hours": args.hours, "t_read_s": t_read, "t_run_s": t_run,
                      "ratio": t_run / t_read, "hours_per_min": args.hours / (t_run / 60),
                      "rss_1h_mb": rss1, "rss_long_mb": rss3, "rss_3x1h_mb": rssx}))


if __name__ == "__main__":
    main()
