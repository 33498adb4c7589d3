"""Scale-out of the per-run stage: 8 simulated runs with 1 and 2 local workers and on a
2-worker dask.distributed LocalCluster (loopback), in the same invocation.

Prints wall times and the scaling ratios against the serial run (the campaign-level
rheology and report stages, which run once on the client, are skipped).  Every configuration
writes into a fresh OUT (``--force`` semantics), so each does the full work.

Usage: ``python benchmarks/bench_batch.py [--duration-s 120] [--workdir DIR]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from trispec.pipeline.config import Config
from trispec.process import process_campaign as run_campaign
from trispec.simulator import SimConfig, simulate_campaign


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--duration-s", type=float, default=120.0)
    ap.add_argument("--workdir", type=Path, default=None)
    args = ap.parse_args(argv)
    work = args.workdir or Path(tempfile.mkdtemp(prefix="bench_batch_"))
    sim = simulate_campaign(work / "sim", SimConfig.from_options(
        seed=77, nights=2, runs_per_night=4, duration_s=args.duration_s, realities="all",
        video=False))
    # the campaign-level stages (rheology inversion, report) run once on the client
    # whatever the number of workers: left out to measure the per-run stage
    skip = {"report", "rheology"}
    timings = {}
    for label, kw in (("serial (1 worker)", {"workers": 1}),
                      ("2 local workers", {"workers": 2})):
        t = time.perf_counter()
        run_campaign(sim.campaign_dir, work / label.split()[0], Config(), skip=skip, **kw)
        timings[label] = time.perf_counter() - t
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(lambda: __import__("trispec.process"))  # warm imports
        t = time.perf_counter()
        run_campaign(sim.campaign_dir, work / "cluster", Config(), skip=skip, scheduler=client)
        timings["2-worker LocalCluster"] = time.perf_counter() - t
    base = timings["serial (1 worker)"]
    hours = 8 * args.duration_s / 3600
    print(f"8 runs x {args.duration_s:g} s ({hours:.2f} h of recording)")
    for label, t in timings.items():
        print(f"  {label:24s} {t:7.2f} s   speed-up {base / t:5.2f}x")


if __name__ == "__main__":
    main()
