"""``trispec-process simulate OUT``: a simulated raw campaign and its ground truth.

Progress: the simulator has no hook, so the command watches ``OUT/campaign`` fill up
(a run counts as done when the next one is begun, the last when the simulator
returns) and shows a bar with the ETA on a terminal (``--progress``: also when stderr
is not a terminal; ``-q``: never).
"""

from __future__ import annotations

from pathlib import Path

import sys

import click


@click.command()
@click.argument("out", type=click.Path(file_okay=False, path_type=Path))
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=1, show_default=True)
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
@click.option("--spectral-video/--no-spectral-video", default=False, show_default=True,
              help="Write the VIS and NIR (cameras 2 and 3) 16-bit segments.")
@click.option("--spectral-scene", type=click.Choice(["pattern", "layers",
                                                     "layers_no_information"]),
              default="pattern", show_default=True,
              help="What the spectral frames show: a plain pattern, the layer spectra of "
                   "each cycle's friction class, or layer spectra unrelated to friction.")
@click.option("--spectral-noise", type=click.FloatRange(0, 10), default=1.0,
              show_default=True, help="Scale of the spectral sensor noise.")
@click.option("-q", "--quiet", is_flag=True, help="Print only the result.")
@click.option("--progress", "show_progress", is_flag=True,
              help="Show progress also when stderr is not a terminal.")
def simulate(out, seed, nights, runs_per_night, duration_s, realities, video, step_s,
             slip_max_pct, train_speed_kmh, normal_force_n, adcs_rate_hz, gps_rate_hz,
             spectral_video, spectral_scene, spectral_noise, quiet, show_progress):
    """Write a simulated raw campaign to OUT/campaign and its ground truth to OUT/truth."""
    import threading

    from ..reports.progress import ProgressBar
    from ..simulator import SimConfig, SimConfigError, simulate_campaign

    try:
        cfg = SimConfig.from_options(
            seed=seed, nights=nights, runs_per_night=runs_per_night, duration_s=duration_s,
            realities=realities, video=video, step_s=step_s, slip_max_pct=slip_max_pct,
            train_speed_kmh=train_speed_kmh, normal_force_n=normal_force_n,
            adcs_rate_hz=adcs_rate_hz, gps_rate_hz=gps_rate_hz,
            spectral_video=spectral_video or spectral_scene != "pattern",
            spectral_scene=spectral_scene, spectral_noise=spectral_noise)
    except SimConfigError as exc:
        raise click.UsageError(str(exc)) from None
    total = nights * runs_per_night
    bar = ProgressBar(quiet=quiet, always=show_progress)
    stop = threading.Event()

    def watch():
        camp = out / "campaign"
        while not stop.wait(0.5):
            begun = sum(1 for d in camp.glob("*/*") if d.is_dir()) if camp.is_dir() else 0
            done = min(max(begun - 1, 0), total)
            bar.overall("runs", done, total)
            bar("simulate", done, total)

    watcher = threading.Thread(target=watch, daemon=True)
    if bar.active:
        bar.overall("runs", 0, total)
        bar("simulate", 0, total)
        watcher.start()
    from ..simulator import SimulatorError

    try:
        res = simulate_campaign(out, cfg)
    except SimulatorError as exc:
        bar.close()
        raise click.UsageError(str(exc)) from None
    except KeyboardInterrupt:
        bar.close()
        click.echo(f"interrupted: {out} holds an incomplete campaign; remove it before "
                   "simulating into it again", err=True)
        sys.exit(130)
    finally:
        stop.set()
        if watcher.is_alive():
            watcher.join()
    if bar.active:
        bar.overall("runs", total, total)
        bar("simulate", total, total)
    bar.close()
    click.echo(f"campaign: {res.campaign_dir}\ntruth:    {res.truth_dir}")
