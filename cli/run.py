"""``trispec-process run CAMPAIGN``: process a raw campaign into OUT.

Exit status: 0 when every run was processed, 1 when at least one run failed (the
others are still processed and written; ``OUT/runs.csv`` says which and why), 2 when
the campaign itself cannot be read or used (no calibration, bad options, an unsafe
layout, OUT not writable, disk full), 130 when interrupted.  Heavy imports are inside
the command, so ``--help`` does not wait for them.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click


@click.command()
@click.argument("campaign", type=click.Path(file_okay=False, path_type=Path))
@click.option("-o", "--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              default=Path("trispec_out"), show_default=True,
              help="Output directory (never inside the campaign).")
@click.option("--night", "nights", multiple=True,
              help="Process only this night (name or glob; repeatable).")
@click.option("--workers", type=click.IntRange(1, 256), default=1, show_default=True,
              help="Local processes for the per-run stage.")
@click.option("--config", "config_file", type=click.Path(dir_okay=False, exists=True,
                                                          path_type=Path),
              help="TOML file overriding processing defaults (see trispec.pipeline.config).")
@click.option("--force", is_flag=True,
              help="Redo every selected run, even those whose inputs are unchanged.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Send the per-run stage to this dask.distributed scheduler "
                   "(e.g. tcp://host:8786); workers must see CAMPAIGN at the same path.")
@click.option("--clips", "clips_mode", type=click.Choice(["copy", "overlay"]), default="copy",
              show_default=True,
              help="copy: the recorded JPEG frames as they are (clips the size of the raw "
                   "video) with the curve id, class and live slip/COF in a .srt subtitle "
                   "beside each clip; overlay: the same text burned into the frames "
                   "(re-encoded at the source's JPEG quality, larger files).")
@click.option("--clips-lossless", is_flag=True, hidden=True,
              help="Same as --clips copy (kept for old scripts).")
@click.option("--skip", default="", show_default=False,
              help="Comma list of outputs to leave out: clips, pictures, mcap, report, "
                   "rheology.")
@click.option("-q", "--quiet", is_flag=True, help="Print only errors and the summary.")
@click.option("--progress", "show_progress", is_flag=True,
              help="Show the progress bars also when stderr is not a terminal (logs); "
                   "by default they are shown on a terminal only.")
def run(campaign, out_dir, nights, workers, config_file, force, scheduler, clips_mode,
        clips_lossless, skip, quiet, show_progress):
    """Process the raw campaign CAMPAIGN into OUT (classifier.csv, curves, KML/KMZ, ...).

    Incremental: runs whose inputs, calibration, configuration and software version are
    unchanged since the last run into OUT are not processed again (OUT/manifest.json);
    an interrupted invocation is finished by the next one.  Progress: a bar per stage
    with the overall ETA (runs done of runs selected) on a terminal, nothing on a
    non-terminal unless --progress.
    """
    from ..ingest.calibration import CalibrationError
    from ..process import process_campaign
    from ..reports.writer import check_skip
    from ..pipeline.config import Config
    from ..pipeline.stats import is_true

    try:
        cfg = Config.from_toml(config_file) if config_file else Config()
    except (ValueError, TypeError, OSError) as exc:
        raise click.UsageError(str(exc)) from None
    try:
        skip_set = check_skip(skip)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--skip") from None

    from ..reports.progress import ProgressBar

    bar = ProgressBar(quiet=quiet, always=show_progress)
    try:  # the runs selected, for the overall ETA (the campaign outputs count as one)
        from ..ingest.campaign import discover_campaign

        n_runs = len(discover_campaign(campaign, tuple(nights)).runs)
    except Exception:  # noqa: BLE001 - process_campaign reports the real problem
        n_runs = 0
    counted = [0]
    if n_runs:
        bar.overall("runs", 0, n_runs + 1)
        bar("reading and syncing runs", 0, n_runs)

    def progress(res):
        counted[0] += 1
        if n_runs:
            bar.overall("runs", min(counted[0], n_runs), n_runs + 1)
            bar("reading and syncing runs", min(counted[0], n_runs), n_runs)
        bar.clear()
        n_valid = sum(is_true(r.get("valid")) for r in res.rows)
        state = "stored" if res.cached else "ok    "
        if res.status != "ok":
            click.echo(f"FAILED {res.run_id}: {res.error}", err=True)
        elif not quiet:
            click.echo(f"{state} {res.run_id}: {len(res.rows)} cycles, {n_valid} valid")
        # a run that looks wrong says so, quiet or not (see trispec.pipeline.diagnose)
        for w in res.warnings:
            click.echo(f"WARNING {res.run_id}: {w}", err=True)

    def warn(message):  # campaign-level warnings: quiet or not, like the run warnings
        bar.clear()
        click.echo(f"WARNING {message}", err=True)

    try:
        result = process_campaign(campaign, out_dir, cfg, nights=nights, workers=workers,
                                  progress=progress, skip=skip_set, force=force,
                                  scheduler=scheduler, stage_progress=bar,
                                  clip_mode="lossless" if clips_lossless or
                                  clips_mode == "copy" else "overlay",
                                  notify=warn)
    except (CalibrationError, FileNotFoundError, ValueError) as exc:
        click.echo(f"error: {exc}", err=True)
        sys.exit(2)
    except OSError as exc:  # OUT read-only, not writable, disk full, name too long
        where = f"{exc.filename}: " if exc.filename else ""
        click.echo(f"error: {where}{exc.strerror or exc} (nothing half-written is left; "
                   "fix OUT and run again: the finished runs are kept)", err=True)
        sys.exit(2)
    except KeyboardInterrupt:
        click.echo("interrupted: the finished runs are kept; run again to go on", err=True)
        sys.exit(130)
    n_cyc = sum(len(r.rows) for r in result.runs)
    n_val = sum(sum(is_true(x.get("valid")) for x in r.rows) for r in result.runs)
    bar.close()
    click.echo(f"{len(result.runs)} runs ({len(result.processed)} processed, "
               f"{len(result.failed)} failed), {n_cyc} cycles, {n_val} valid -> {out_dir}")
    sys.exit(1 if result.failed else 0)
