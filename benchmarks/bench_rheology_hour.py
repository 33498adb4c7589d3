r"""Benchmark: the rheology stage on a finished campaign output (one recorded hour).

Run::

    python benchmarks/bench_rheology_hour.py OUT [--campaign DIR] [--repeat N]
        [--workers 1,2] [--profile FILE]

``OUT`` is the output directory of ``trispec-process run`` (``classifier.csv``,
``representative_fits.csv`` and the curve TSVs); ``--campaign`` the campaign directory
whose ``calibration.toml`` gives the measuring wheel (default: the thesis wheel).  The
hour of issue 13 is made with::

    trispec-process run /tmp/i13/bench/hour_6x10min_s113/campaign -o OUT \\
        --skip clips,pictures,mcap,report --workers 2

What is timed is ``rheology_table`` exactly as ``process._rheology`` calls it: the
curve loader on the TSVs, the campaign calibration, ``model``/``min_slip_pct`` from
``provenance.json``, the representative fits, and the mapper of
``trispec.pipeline.executor.mapper(workers, None)`` (the pool made inside the timing,
as the stage does; the tabulated App. H field is dropped before each timing, so that
every one includes building it, as a run does).  Baseline, measured in the same run:
one forward evaluation of the Maxwell-Eyring model (``ehl_cof`` with the App. H
quadrature) of every inverted curve at its prepared bins, as ``bench_rheology.py``;
the stage is reported as a multiple of it.  ``--profile FILE`` writes a cProfile of
one workers=1 pass.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import time
from pathlib import Path

import numpy as np

from trispec.ingest.calibration import load_calibration
from trispec.ingest.curves import read_curve_tsv
from trispec.model import viscoelastic
from trispec.model.layer import ehl_cof, measuring_contact
from trispec.pipeline.executor import mapper
from trispec.pipeline.rheology import prepare_curve, rheology_table
from trispec.pipeline.spectral import read_classifier
from trispec.pipeline.stats import valid_mask


def _inputs(out: Path, campaign: Path | None):
    import pandas as pd

    classifier = read_classifier(out)
    fits = pd.read_csv(out / "representative_fits.csv")
    cfg = json.loads((out / "provenance.json").read_text()).get("config", {})
    rh = cfg.get("rheology", {})
    kw = dict(representative_fits=fits, model=rh.get("model", "auto"))
    if "min_slip_pct" in rh:
        kw["min_slip_pct"] = float(rh["min_slip_pct"])
    calib = load_calibration(campaign / "calibration.toml") if campaign else None

    def load(curve_id):  # as process._curve_loader
        night, run, seq = str(curve_id).split("/")
        return read_curve_tsv(out / night / run / "curves" / f"{int(seq):04d}.tsv")

    return classifier, load, calib, kw


def _baseline(classifier, load, calib, kw):
    """One Maxwell-Eyring forward evaluation (App. H quadrature) of every low curve."""
    valid = valid_mask(classifier)
    low = classifier[valid & (classifier["friction_class"].astype(str) == "low")]
    bins, fn = [], []
    for cid, f in zip(low["curve_id"], low["normal_force_n"], strict=True):
        sp, c = load(cid)
        bins.append(prepare_curve(sp, c, min_slip_pct=kw.get("min_slip_pct", 0.3)).slip_pct)
        fn.append(float(f))
    m = min(b.size for b in bins)
    x = np.array([b[:m] for b in bins])
    contact = measuring_contact(calib, float(np.median(fn)))
    tau = np.full((len(bins), 1), 18e6)
    ehl_cof(x[:2], 80.0, contact, tau[:2], 0.6, 0.46, 2.0, 10.0, 45e6)  # warm-up
    t0 = time.perf_counter()
    ehl_cof(x, 80.0, contact, tau, 0.6, 0.46, 2.0, 10.0, 45e6)
    return time.perf_counter() - t0, len(bins)


def _stage(classifier, load, calib, kw, workers):
    viscoelastic._TABLE.clear()  # each timing builds the App. H table, as a run does
    t0 = time.perf_counter()
    with mapper(workers, None) as pmap:
        table = rheology_table(classifier, load, calib, mapper=pmap, **kw)
    return time.perf_counter() - t0, table


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--campaign", type=Path, default=None)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--profile", type=Path, default=None)
    ap.add_argument("--save", type=Path, default=None, help="write the workers=1 table (CSV)")
    a = ap.parse_args(argv)
    classifier, load, calib, kw = _inputs(a.out, a.campaign)
    t_base = min(_baseline(classifier, load, calib, kw)[0] for _ in range(3))
    n_low = _baseline(classifier, load, calib, kw)[1]
    print(f"baseline: one Maxwell-Eyring forward evaluation of {n_low} curves "
          f"{1e3 * t_base:.1f} ms")
    if a.profile:
        prof = cProfile.Profile()
        prof.enable()
        rheology_table(classifier, load, calib, **kw)
        prof.disable()
        prof.dump_stats(str(a.profile))
        print(f"profile (workers=1) -> {a.profile}")
    for workers in [int(w) for w in a.workers.split(",")]:
        best, table = np.inf, None
        for _ in range(a.repeat):
            t, table = _stage(classifier, load, calib, kw, workers)
            best = min(best, t)
        n = int((table["kind"] != "class").sum())
        models = table["model"].value_counts().to_dict()
        print(f"workers={workers}: stage {best:.2f} s (best of {a.repeat}), {n} curves, "
              f"{n / best:.1f} curves/s, {best / t_base:.0f}x baseline; models {models}")
        if a.save and workers == 1:
            table.to_csv(a.save, index=False)


if __name__ == "__main__":
    main()
