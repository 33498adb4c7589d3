"""Everything ``trispec-process run`` makes, for one recorded hour (issue 13 item 4).

Simulates one night of ``--runs`` runs of ``--minutes`` each (default 6 x 10 min: one
recorded hour, camera-1 video on, every part-C reality on), then times, in this process
with ``--workers`` worker processes (default 2):

- the core pass alone (``--skip clips,pictures,mcap,report,rheology``), the baseline;
- the whole job (clips, pictures, MCAP, KML/KMZ, report, rheology) into a fresh OUT,
  with the time each campaign-level writer stage took (from the progress hook) and the
  rest (reading, sync, cycles, fits and the per-run writers, overlapped on the workers);
- peak resident memory of this process and of its children.

Prints a table (``--markdown`` for the README) with each figure and its ratio to the
core pass.  The simulated campaign is kept in ``--workdir`` (simulating an hour with
video takes about a minute) and reused when its options match.

Usage: ``python benchmarks/bench_hour.py [--runs 6] [--minutes 10] [--workers 2]
[--workdir DIR] [--markdown]``.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

from trispec.process import process_campaign
from trispec.simulator import SimConfig, simulate_campaign

CORE_SKIP = frozenset({"clips", "pictures", "mcap", "report", "rheology"})


def campaign(workdir: Path, runs: int, minutes: float, seed: int = 7) -> Path:
    key = {"runs": runs, "minutes": minutes, "seed": seed, "video": True}
    root = workdir / f"hour_{runs}x{minutes:g}_{seed}"
    stamp = root / "options.json"
    if stamp.is_file() and json.loads(stamp.read_text()) == key:
        return root / "campaign"
    shutil.rmtree(root, ignore_errors=True)
    t = time.perf_counter()
    cfg = SimConfig.from_options(seed=seed, nights=1, runs_per_night=runs,
                                 duration_s=minutes * 60.0, realities="all", video=True)
    simulate_campaign(root, cfg)
    stamp.write_text(json.dumps(key))
    print(f"simulated {runs} x {minutes:g} min in {time.perf_counter() - t:.0f} s",
          file=sys.stderr)
    return root / "campaign"


class StageClock:
    """Attributes the time between two progress calls to the stage of the later one."""

    def __init__(self):
        self.last = time.perf_counter()
        self.spent: dict[str, float] = {}

    def _tick(self, stage: str) -> None:
        now = time.perf_counter()
        self.spent[stage] = self.spent.get(stage, 0.0) + now - self.last
        self.last = now

    def stage(self, stage, done, total):
        self._tick(str(stage).split(" ")[0])

    def run(self, res):
        self._tick("runs (read .. fit, per-run outputs)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=6)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--workdir", type=Path, default=Path(tempfile.gettempdir()) / "trispec_bench")
    ap.add_argument("--markdown", action="store_true")
    a = ap.parse_args(argv)
    a.workdir.mkdir(parents=True, exist_ok=True)
    camp = campaign(a.workdir, a.runs, a.minutes)
    raw_mb = sum(p.stat().st_size for p in camp.rglob("*") if p.is_file()) / 1e6
    video_mb = sum(p.stat().st_size for p in camp.rglob("*.avi")) / 1e6

    out_core = a.workdir / "out_core"
    shutil.rmtree(out_core, ignore_errors=True)
    t = time.perf_counter()
    core = process_campaign(camp, out_core, workers=a.workers, skip=CORE_SKIP)
    t_core = time.perf_counter() - t

    out = a.workdir / "out_all"
    shutil.rmtree(out, ignore_errors=True)
    clock = StageClock()
    t = time.perf_counter()
    res = process_campaign(camp, out, workers=a.workers, progress=clock.run,
                           stage_progress=clock.stage)
    t_all = time.perf_counter() - t
    clock._tick("rest (reduction, manifest)")
    clips_mb = sum(p.stat().st_size for p in out.rglob("clips/*") if p.is_file()) / 1e6
    rss = {w: resource.getrusage(getattr(resource, w)).ru_maxrss / 1024
           for w in ("RUSAGE_SELF", "RUSAGE_CHILDREN")}
    n_curves = sum(len(r.rows) for r in res.runs)
    n_valid = sum(bool(x.get("valid")) for r in res.runs for x in r.rows)

    rows = [("core pass (baseline: --skip clips,pictures,mcap,report,rheology)", t_core, 1.0),
            ("everything", t_all, t_all / t_core)]
    rows += [(f"  of which {k}", v, v / t_core) for k, v in
             sorted(clock.spent.items(), key=lambda kv: -kv[1])]
    title = (f"{a.runs} runs x {a.minutes:g} min ({a.runs * a.minutes / 60:.2f} recorded h, "
             f"{raw_mb:.0f} MB raw of which {video_mb:.0f} MB video), {n_curves} cycles, "
             f"{n_valid} valid, {a.workers} workers")
    if a.markdown:
        print(f"{title}\n\n| stage | wall time [s] | ratio to the core pass |\n| --- | ---: | ---: |")
        for name, s, r in rows:
            print(f"| {name.strip()} | {s:.1f} | {r:.2f} |")
        print(f"| peak RSS: main process / largest worker | {rss['RUSAGE_SELF']:.0f} MB / "
              f"{rss['RUSAGE_CHILDREN']:.0f} MB | |")
        print(f"| clips on disk / raw video | {clips_mb:.0f} MB / {video_mb:.0f} MB | "
              f"{clips_mb / max(video_mb, 1e-9):.2f} |")
    else:
        print(title)
        for name, s, r in rows:
            print(f"{name:<70s} {s:8.1f} s  x{r:6.2f}")
        print(f"peak RSS main {rss['RUSAGE_SELF']:.0f} MB, children {rss['RUSAGE_CHILDREN']:.0f} MB;"
              f" clips {clips_mb:.0f} MB for {video_mb:.0f} MB raw video "
              f"({clips_mb / max(video_mb, 1e-9):.2f}x)")
    del core


if __name__ == "__main__":
    main()
