"""Shared fixtures: simulated campaigns made once per session."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from trispec.simulator import SimConfig, simulate_campaign  # noqa: E402


def make_campaign(root: Path, **options):
    """Simulate a campaign into ``root`` (SimConfig.from_options keywords)."""
    cfg = SimConfig.from_options(**options)
    return simulate_campaign(root, cfg)


@pytest.fixture(scope="session")
def full_campaign(tmp_path_factory):
    """Three nights x 2 runs x 4 min, every part-C reality on, camera-1 video on."""
    root = tmp_path_factory.mktemp("full")
    return make_campaign(root, seed=11, nights=3, runs_per_night=2, duration_s=240.0,
                         realities="all", video=True)


@pytest.fixture(scope="session")
def full_output(full_campaign, tmp_path_factory):
    """``trispec-process run`` on the full campaign through the CLI."""
    from click.testing import CliRunner

    from trispec.cli import cli

    out = tmp_path_factory.mktemp("full_out") / "out"
    # clips, MCAP, the report (tests/test_reports_*.py) and the rheology stage
    # (tests/test_rheology_stage.py) are tested on their own
    res = CliRunner().invoke(cli, ["run", str(full_campaign.campaign_dir), "-o", str(out), "-q",
                                   "--skip", "clips,mcap,report,rheology"])
    return out, res
