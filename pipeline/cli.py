"""The ``trispec-process`` command line: thin wrappers over the library.

Exit status of ``run``: 0 when every run was processed, 1 when at least one run
failed (the others are still processed and written; ``OUT/runs.csv`` says which and
why), 2 when the campaign itself cannot be read (no calibration, bad options).
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .. import __version__


@click.group()
@click.version_option(__version__, prog_name="trispec-process")
def cli():
    """Process TriSpec tribometer campaigns into checked traction curves."""


@cli.command()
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
@click.option("--clips-lossless", is_flag=True,
              help="Cut clips by copying the JPEG packets (no overlay, no re-encoding).")
@click.option("--skip", default="", show_default=False,
              help="Comma list of outputs to leave out: clips, pictures, mcap, report, "
                   "rheology.")
@click.option("-q", "--quiet", is_flag=True, help="Print only errors and the summary.")
def run(campaign, out_dir, nights, workers, config_file, force, scheduler, clips_lossless,
        skip, quiet):
    """Process the raw campaign CAMPAIGN into OUT (classifier.csv, curves, KML/KMZ, ...).

    Incremental: runs whose inputs, calibration, configuration and software version are
    unchanged since the last run into OUT are not processed again (OUT/manifest.json);
    an interrupted invocation is finished by the next one.
    """
    from ..ingest.calibration import CalibrationError
    from .config import Config
    from .runner import run_campaign

    from ..reports.writer import SKIPPABLE

    try:
        cfg = Config.from_toml(config_file) if config_file else Config()
    except (ValueError, TypeError, OSError) as exc:
        raise click.UsageError(str(exc)) from None
    skip_set = frozenset(s.strip() for s in skip.split(",") if s.strip())
    if skip_set - SKIPPABLE:
        raise click.BadParameter(f"{sorted(skip_set - SKIPPABLE)}; allowed values are "
                                 f"{sorted(SKIPPABLE)}", param_hint="--skip")

    from ..reports.progress import ProgressBar

    bar = ProgressBar(quiet=quiet)

    def progress(res):
        n_valid = sum(bool(r.get("valid")) for r in res.rows)
        state = "stored" if getattr(res, "cached", False) else "ok    "
        if res.status != "ok":
            click.echo(f"FAILED {res.run_id}: {res.error}", err=True)
        elif not quiet:
            click.echo(f"{state} {res.run_id}: {len(res.rows)} cycles, {n_valid} valid")
        # a run that looks wrong says so, quiet or not (see trispec.pipeline.diagnose)
        for w in getattr(res, "warnings", []) or []:
            click.echo(f"WARNING {res.run_id}: {w}", err=True)

    try:
        result = run_campaign(campaign, out_dir, cfg, nights=nights, workers=workers,
                              progress=progress, skip=skip_set, force=force,
                              scheduler=scheduler, stage_progress=bar,
                              clip_mode="lossless" if clips_lossless else "overlay")
    except (CalibrationError, FileNotFoundError, ValueError) as exc:
        click.echo(f"error: {exc}", err=True)
        sys.exit(2)
    n_cyc = sum(len(r.rows) for r in result.runs)
    n_val = sum(sum(bool(x.get("valid")) for x in r.rows) for r in result.runs)
    bar.close()
    click.echo(f"{len(result.runs)} runs ({len(result.processed)} processed, "
               f"{len(result.failed)} failed), {n_cyc} cycles, {n_val} valid -> {out_dir}")
    sys.exit(1 if result.failed else 0)


@cli.command()
@click.argument("out", type=click.Path(file_okay=False, path_type=Path))
@click.option("--seed", type=int, default=1, show_default=True)
@click.option("--nights", type=click.IntRange(1, 100), default=2, show_default=True)
@click.option("--runs-per-night", type=click.IntRange(1, 100), default=2, show_default=True)
@click.option("--duration-s", type=click.FloatRange(10, 6 * 3600), default=120.0,
              show_default=True, help="Length of each run [s].")
@click.option("--realities", default="all", show_default=True,
              help="'all', 'none' or a comma list of part-C realities to switch on.")
@click.option("--video/--no-video", default=True, show_default=True,
              help="Write camera-1 AVI segments.")
@click.option("--step-s", type=float, default=1.5, show_default=True,
              help="Recorder: time of one of the four steps of a cycle [s] (1.0-2.0).")
@click.option("--slip-max-pct", type=float, default=None,
              help="Recorder: largest nominal slip [%] (up to 20; default 11 km/h of "
                   "speed difference).")
@click.option("--train-speed-kmh", type=float, default=80.0, show_default=True,
              help="Recorder: nominal train speed [km/h] (30-108).")
@click.option("--normal-force-n", type=float, default=1200.0, show_default=True,
              help="Recorder: normal-force set point [N].")
@click.option("--adcs-rate-hz", type=float, default=1000.0, show_default=True,
              help="Recorder: true adcs.log rate [Hz] (999.5-1000.5; stamps exact).")
@click.option("--gps-rate-hz", type=float, default=10.0, show_default=True,
              help="Recorder: wissel.gpslog rate [Hz].")
def simulate(out, seed, nights, runs_per_night, duration_s, realities, video, step_s,
             slip_max_pct, train_speed_kmh, normal_force_n, adcs_rate_hz, gps_rate_hz):
    """Write a simulated raw campaign to OUT/campaign and its ground truth to OUT/truth."""
    from ..simulator import SimConfig, SimConfigError, simulate_campaign

    try:
        cfg = SimConfig.from_options(
            seed=seed, nights=nights, runs_per_night=runs_per_night, duration_s=duration_s,
            realities=realities, video=video, step_s=step_s, slip_max_pct=slip_max_pct,
            train_speed_kmh=train_speed_kmh, normal_force_n=normal_force_n,
            adcs_rate_hz=adcs_rate_hz, gps_rate_hz=gps_rate_hz)
    except SimConfigError as exc:
        raise click.UsageError(str(exc)) from None
    res = simulate_campaign(out, cfg)
    click.echo(f"campaign: {res.campaign_dir}\ntruth:    {res.truth_dir}")


from .cli_invert import invert  # noqa: E402
from .cli_model import model  # noqa: E402

cli.add_command(model)
cli.add_command(invert)


def main():
    """Console-script entry point."""
    cli()
