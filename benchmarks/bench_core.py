"""Speed of the core pass against the parse limit, and peak memory (issue 13).

On one simulated recorded hour (by default 6 runs of 10 min, every part-C reality on
except garbage lines, no video), in one process with the page cache warm, prints the
time of

- ``pyarrow.csv.read_csv`` over all the logs, stamps parsed natively as
  ``timestamp[ns, UTC]`` and values as numbers (the baseline: what the machine can do);
- our reading (``read_run_logs``: every check of the readers), sync + cycles, the
  Eq. 5.2 fit, writing the curve TSVs, and the whole core pass
  (``process_campaign`` with ``--skip clips,pictures,mcap,report,rheology``),

each with its ratio to the baseline, and the core-pass throughput ratio (baseline time
over core-pass time: the share of the parse limit the core pass reaches; target 0.3).
The core pass is timed with one worker (``--workers``, default 1) and, with
``--workers-also 2`` (the default), with two: pyarrow's reader runs its parse on
every core, so the two-worker figure is the like-for-like one on a 2-core machine;
both ratios are printed.
Then the peak resident memory (VmHWM of a fresh process) of the core pass over one run
of 1 h and one of 3 h.  No timing is asserted anywhere; the figures depend on the load
of the machine, the ratios much less (both sides are measured in the same run).

Usage::

    python benchmarks/bench_core.py [--runs 6] [--minutes 10] [--repeat 2]
        [--mem-hours 1,3] [--workers 1] [--workers-also 2] [--workdir DIR] [--markdown]

``--runs 2 --minutes 2 --mem-hours ''`` is a quick smoke run.  Simulating the 3 h run
takes a few minutes and ~700 MB of disk; the simulated campaigns are kept in
``--workdir`` and reused.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.csv as pacsv

from trispec.simulator import Realities, SimConfig, simulate_campaign

SKIP = ("clips", "pictures", "mcap", "report", "rheology")
LOGS = ("adcs.log", "counters.log", "tacho.log", "wissel.gpslog", "1.log", "2.log", "3.log")


def simulate(root: Path, runs: int, seconds: float, seed: int) -> Path:
    """The simulated campaign in ``root`` (made once; garbage lines off, see below)."""
    camp = root / "campaign"
    if (camp / "calibration.toml").is_file():
        return camp
    # plain pyarrow cannot read past a line of non-UTF-8 junk, so the baseline runs
    # without garbage lines; every other part-C reality is on
    realities = Realities.all().replace(garbage_line=False)
    cfg = SimConfig.from_options(seed=seed, nights=1, runs_per_night=runs,
                                 duration_s=seconds, realities=realities, video=False)
    if root.exists():
        shutil.rmtree(root)
    return simulate_campaign(root, cfg).campaign_dir


def log_files(campaign: Path) -> list[Path]:
    return [p for run in sorted(q.parent for q in campaign.rglob("adcs.log"))
            for p in (run / name for name in LOGS) if p.is_file()]


def pyarrow_parse(path: Path) -> int:
    """The baseline: pyarrow's CSV reader, stamps as timestamps, values as numbers."""
    with open(path, "rb") as fh:
        first = fh.readline()
    header = first.startswith(b"#")
    ncol = first.count(b"\t") + 1
    tab = pacsv.read_csv(
        path,
        read_options=pacsv.ReadOptions(skip_rows=int(header),
                                       column_names=[f"c{i}" for i in range(ncol)]),
        parse_options=pacsv.ParseOptions(delimiter="\t", invalid_row_handler=lambda r: "skip"),
        convert_options=pacsv.ConvertOptions(column_types={"c0": pa.timestamp("ns", "UTC")}))
    return tab.num_rows


#: CPU seconds [s] of the last best_of's fastest call: this process (every thread) and
#: its reaped children (the worker pool, joined before process_campaign returns).
LAST_CPU = {}


def _cpu() -> float:
    s = resource.getrusage(resource.RUSAGE_SELF)
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


def best_of(repeat: int, func, key: str | None = None):
    """(least wall time of ``repeat`` calls [s], the last result).

    With ``key``, the CPU time of the fastest call goes into ``LAST_CPU[key]``: on a
    machine shared with other work the wall time of both sides of a ratio grows with
    the load, the CPU time much less.
    """
    best, out = float("inf"), None
    for _ in range(max(1, repeat)):
        c, t = _cpu(), time.perf_counter()
        out = func()
        wall, cpu = time.perf_counter() - t, _cpu() - c
        if wall < best:
            best = wall
            if key:
                LAST_CPU[key] = cpu
    return best, out


def stages(campaign: Path, work: Path, repeat: int, workers: int,
           more_workers: tuple = ()) -> dict:
    """Times of the stages over ``campaign`` in this process [s]."""
    from trispec.ingest.calibration import load_calibration
    from trispec.ingest.campaign import discover_campaign
    from trispec.pipeline.config import Config
    from trispec.pipeline.cycles import cut_cycles
    from trispec.pipeline.run import _fit, read_run_logs
    from trispec.pipeline.sync import synchronise
    from trispec.process import process_campaign
    from trispec.reports.curves import write_curve_tsv

    files = log_files(campaign)
    size = sum(p.stat().st_size for p in files)
    for p in files:          # warm the page cache
        p.read_bytes()
    camp = discover_campaign(campaign)
    cfg = Config()
    calibs = [load_calibration(camp.calibration, s.night_calibration) for s in camp.runs]

    out = {"log_mb": size / 1e6, "runs": len(camp.runs)}
    out["baseline_s"], rows = best_of(repeat, lambda: sum(pyarrow_parse(p) for p in files),
                                      "baseline")
    out["rows"] = rows
    out["read_s"], logs = best_of(repeat, lambda: [read_run_logs(s, cfg)[0] for s in camp.runs],
                                  "read")

    def sync_cycles():
        return [cut_cycles(synchronise(s, lg, c, cfg), cfg).cycles
                for s, lg, c in zip(camp.runs, logs, calibs, strict=True)]
    out["sync_cycles_s"], cycles = best_of(repeat, sync_cycles, "sync_cycles")
    logs = None   # free the tables
    out["cycles"] = sum(len(c) for c in cycles)
    out["fit_s"], _ = best_of(1, lambda: [_fit(c, cfg) for c in cycles])

    curves = [(c.slip_pct[::cfg.tsv_decimation], c.cof[::cfg.tsv_decimation])
              for run in cycles for c in run if len(c.slip_pct)]
    tsv_dir = work / "tsv"

    def write_tsvs():
        tsv_dir.mkdir(parents=True, exist_ok=True)
        for i, (s, f) in enumerate(curves):
            write_curve_tsv(tsv_dir / f"{i:04d}.tsv", s, f)
    out["tsv_s"], _ = best_of(repeat, write_tsvs)
    out["tsv_files"] = len(curves)
    shutil.rmtree(tsv_dir, ignore_errors=True)
    cycles = curves = None

    def core():
        dest = work / "core_out"
        shutil.rmtree(dest, ignore_errors=True)
        return process_campaign(campaign, dest, cfg, skip=set(SKIP), workers=workers)
    out["core_s"], res = best_of(repeat, core, "core")
    out["core_cycles"] = sum(len(r.rows) for r in res.runs)
    out["workers"] = workers
    out["core_more"] = {}
    for w in more_workers:
        if w != workers:
            out["core_more"][w], _ = best_of(
                repeat, lambda w=w: process_campaign(
                    campaign, _fresh(work / "core_out"), cfg, skip=set(SKIP), workers=w),
                f"core_{w}")
    out["cpu"] = dict(LAST_CPU)
    return out


def _fresh(dest: Path) -> Path:
    shutil.rmtree(dest, ignore_errors=True)
    return dest


def peak_rss(campaign: Path, out: Path, workers: int = 1) -> tuple[float, float]:
    """(wall s, peak RSS MB) of the core pass in a fresh process.

    The peak is the child's VmHWM: ``ru_maxrss`` would carry the parent's peak over
    fork and exec, VmHWM does not.
    """
    code = (
        "import sys, time\n"
        "from trispec.process import process_campaign\n"
        "t = time.perf_counter()\n"
        f"process_campaign(sys.argv[1], sys.argv[2], skip={set(SKIP)!r}, workers={workers})\n"
        "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0].split()[1]\n"
        "print(time.perf_counter() - t, int(hwm) / 1024)\n")
    shutil.rmtree(out, ignore_errors=True)
    res = subprocess.run([sys.executable, "-c", code, str(campaign), str(out)],
                         capture_output=True, text=True, check=True)
    wall, rss = map(float, res.stdout.split()[-2:])
    return wall, rss


def markdown(r: dict) -> str:
    """The README table."""
    b = r["baseline_s"]
    rows = [("`pyarrow.csv.read_csv` of all logs (baseline)", b),
            ("our reading (`read_run_logs`, every check)", r["read_s"]),
            ("sync + cycles", r["sync_cycles_s"]),
            ("Eq. 5.2 fit", r["fit_s"]),
            (f"{r['tsv_files']} curve TSVs", r["tsv_s"]),
            ("whole core pass (`--skip " + ",".join(SKIP) + "`)", r["core_s"])]
    lines = [f"One simulated recorded hour: {r['runs']} runs, {r['log_mb']:.0f} MB of logs, "
             f"{r['rows']:,} lines, {r['core_cycles']} cycles; workers = {r['workers']}.",
             "", "| stage | time [s] | ratio to the baseline |", "| --- | ---: | ---: |"]
    lines += [f"| {name} | {t:.2f} | {t / b:.2f} |" for name, t in rows]
    for w, t in sorted(r.get("core_more", {}).items()):
        lines.append(f"| whole core pass, workers = {w} | {t:.2f} | {t / b:.2f} |")
    lines += ["", f"Core-pass throughput: **{b / r['core_s']:.2f} x** the pyarrow parse "
              f"throughput with workers = {r['workers']}"
              + "".join(f", **{b / t:.2f} x** with workers = {w}"
                        for w, t in sorted(r.get("core_more", {}).items()))
              + " (target >= 0.3; pyarrow parses on every core)."]
    cpu = r.get("cpu", {})
    if "baseline" in cpu:
        cb = cpu["baseline"]
        lines += ["", "CPU time (this process and its workers) of the same calls, which depends "
                  "much less on the load of the machine: baseline "
                  f"{cb:.2f} s; " + "; ".join(
                      f"{k.replace('_', ' = ', 1) if k.startswith('core_') else k} {v:.2f} s "
                      f"({v / cb:.2f} x)" for k, v in cpu.items() if k != "baseline") + "."]
    if r.get("memory"):
        lines += ["", "| run length | peak RSS [MB] | wall [s] |", "| --- | ---: | ---: |"]
        lines += [f"| {h:g} h | {m:.0f} | {w:.1f} |" for h, (w, m) in r["memory"].items()]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=6)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=2, help="best of this many (default 2)")
    ap.add_argument("--mem-hours", default="1,3",
                    help="run lengths [h] for the peak-memory processes ('' for none)")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--workers-also", default="2",
                    help="more worker counts to time the core pass with ('' for none)")
    ap.add_argument("--seed", type=int, default=113)
    ap.add_argument("--workdir", type=Path, default=None)
    ap.add_argument("--markdown", action="store_true", help="print the README table")
    args = ap.parse_args(argv)
    work = args.workdir or Path(tempfile.mkdtemp(prefix="bench_core_"))
    work.mkdir(parents=True, exist_ok=True)
    print(f"work dir: {work}", file=sys.stderr)

    camp = simulate(work / f"hour_{args.runs}x{args.minutes:g}min_s{args.seed}", args.runs,
                    args.minutes * 60.0, args.seed)
    more = tuple(int(x) for x in args.workers_also.split(",") if x.strip())
    r = stages(camp, work, args.repeat, args.workers, more)
    b = r["baseline_s"]
    print(f"\n{r['runs']} runs, {r['log_mb']:.0f} MB of logs, {r['rows']} lines, "
          f"{r['cycles']} cycles (best of {args.repeat}, workers {args.workers})")
    for name, key in (("pyarrow.csv.read_csv (baseline)", "baseline_s"),
                      ("our reading", "read_s"), ("sync + cycles", "sync_cycles_s"),
                      ("fit", "fit_s"), (f"{r['tsv_files']} curve TSVs", "tsv_s"),
                      ("whole core pass", "core_s")):
        print(f"  {name:34s} {r[key]:7.2f} s   {r[key] / b:6.2f} x baseline")
    for w, t in sorted(r["core_more"].items()):
        print(f"  {'whole core pass, workers ' + str(w):34s} {t:7.2f} s   {t / b:6.2f} x baseline")
    print(f"  core-pass throughput ratio         {b / r['core_s']:7.2f}  (workers {r['workers']}; "
          "target >= 0.3)")
    for w, t in sorted(r["core_more"].items()):
        print(f"  core-pass throughput ratio         {b / t:7.2f}  (workers {w})")
    cpu = r.get("cpu", {})
    if "baseline" in cpu:
        cb = cpu["baseline"]
        print(f"  CPU time [s] (this process and its workers; less sensitive to load):")
        print(f"    baseline {cb:.2f}" + "".join(
            f", {k} {v:.2f} ({v / cb:.2f} x)" for k, v in cpu.items() if k != "baseline"))
        for k in ("core", *(f"core_{w}" for w in sorted(r["core_more"]))):
            if k in cpu:
                print(f"  core-pass CPU ratio ({k:7s})         {cb / cpu[k]:7.2f}  "
                      "(baseline CPU / core-pass CPU)")
    per_tsv = 1e3 * r["tsv_s"] / max(r["tsv_files"], 1)
    print(f"  per curve TSV (text and atomic write) {per_tsv:5.2f} ms")

    r["memory"] = {}
    for h in [float(x) for x in args.mem_hours.split(",") if x.strip()]:
        c = simulate(work / f"mem_{h:g}h", 1, h * 3600.0, 100 + int(10 * h))
        r["memory"][h] = peak_rss(c, work / f"mem_out_{h:g}h")
        print(f"  peak RSS, one {h:g} h run            {r['memory'][h][1]:7.0f} MB "
              f"({r['memory'][h][0]:.1f} s)")
    if args.markdown:
        print("\n" + markdown(r))
    print(json.dumps({k: v for k, v in r.items() if k not in ("memory", "core_more")}
                     | {"memory": {str(k): v for k, v in r["memory"].items()},
                        "core_more": {str(k): v for k, v in r["core_more"].items()}}))


if __name__ == "__main__":
    main()
