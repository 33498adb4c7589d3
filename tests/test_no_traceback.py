"""No traceback reaches the user: environment errors and odd inputs end in one message
and the documented exit code (issue 16.7).
"""

from __future__ import annotations

import shutil
from pathlib import Path

from click.testing import CliRunner

from trispec.cli import cli

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "campaign"
SKIP = ["--skip", "pictures,clips,mcap,report,rheology"]


def _no_traceback(res):
    assert "Traceback" not in res.output, res.output
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)


def test_out_that_cannot_be_made_is_one_message(tmp_path):
    out = tmp_path / ("x" * 300) / "out"          # a name too long for the file system
    res = CliRunner().invoke(cli, ["run", str(SAMPLE), "-o", str(out), "-q", *SKIP])
    _no_traceback(res)
    assert res.exit_code == 2 and "error:" in res.output, res.output


def test_a_campaign_without_any_cycle_writes_empty_outputs(tmp_path):
    camp = tmp_path / "campaign"
    shutil.copytree(SAMPLE, camp)
    for log in camp.glob("*/*/adcs.log"):            # the wheel never touches the rail
        lines = log.read_bytes().split(b"\n")
        fixed = [ln if ln.startswith(b"#") or ln.count(b"\t") != 3
                 else ln.rsplit(b"\t", 1)[0] + (b"\t0.0000\r" if ln.endswith(b"\r") else
                                                b"\t0.0000")
                 for ln in lines]
        log.write_bytes(b"\n".join(fixed))
    out = tmp_path / "out"
    for _ in range(2):                               # and again, from the stored records
        res = CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), "-q",
                                       "--skip", "clips,mcap,rheology"])
        _no_traceback(res)
        assert res.exit_code == 0, res.output
        assert "0 cycles" in res.output
    assert (out / "campaign.kmz").is_file() and (out / "report" / "index.html").is_file()


def test_invert_on_a_picture_is_one_message(tmp_path):
    png = tmp_path / "curve.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4)
    res = CliRunner().invoke(cli, ["invert", str(png)])
    _no_traceback(res)
    assert res.exit_code != 0 and "not a text file" in res.output, res.output


def test_bad_simulator_option_is_a_usage_error(tmp_path):
    res = CliRunner().invoke(cli, ["simulate", str(tmp_path / "s"), "--realities", "foo"])
    _no_traceback(res)
    assert res.exit_code == 2 and "Invalid reality" in res.output, res.output


def test_bad_config_value_is_a_usage_error(tmp_path):
    conf = tmp_path / "c.toml"
    conf.write_text("fs_hz = 0\n")
    res = CliRunner().invoke(cli, ["run", str(SAMPLE), "-o", str(tmp_path / "o"),
                                   "--config", str(conf)])
    _no_traceback(res)
    assert res.exit_code == 2 and "fs_hz" in res.output, res.output


def test_a_second_run_into_the_same_out_is_refused(tmp_path):
    from trispec.manifest import locked

    out = tmp_path / "out"
    out.mkdir()
    with locked(out):                       # another invocation is writing into OUT
        res = CliRunner().invoke(cli, ["run", str(SAMPLE), "-o", str(out), "-q", *SKIP])
    _no_traceback(res)
    assert res.exit_code == 2 and "another trispec-process run" in res.output, res.output
    res = CliRunner().invoke(cli, ["run", str(SAMPLE), "-o", str(out), "-q", *SKIP])
    assert res.exit_code == 0, res.output    # the lock went with its holder


def test_damaged_manifest_and_record_are_rebuilt(tmp_path):
    import json

    import pytest

    out = tmp_path / "out"
    assert CliRunner().invoke(cli, ["run", str(SAMPLE), "-o", str(out), "-q",
                                    *SKIP]).exit_code == 0
    want = (out / "classifier.csv").read_bytes()
    (out / "manifest.json").write_text(json.dumps([1, 2, 3]))          # wrong shape
    rec = next(out.glob("*/*/run.json"))
    rec.write_text(rec.read_text()[:100])                             # truncated
    with pytest.warns(UserWarning, match="manifest.json: unreadable or not a manifest"):
        res = CliRunner().invoke(cli, ["run", str(SAMPLE), "-o", str(out), "-q", *SKIP])
    _no_traceback(res)
    assert res.exit_code == 0, res.output
    assert (out / "classifier.csv").read_bytes() == want
    json.loads(rec.read_text())                                       # the record healed


def test_night_matching_nothing_is_a_usage_error(tmp_path):
    res = CliRunner().invoke(cli, ["run", str(SAMPLE), "-o", str(tmp_path / "o"), "-q",
                                   "--night", "2009-*", *SKIP])
    _no_traceback(res)
    assert res.exit_code == 2 and "no night of the campaign matches" in res.output
    assert "2008-10-14_hoekselijn" in res.output


def test_unreadable_run_toml_warns_and_long_header_is_bounded(tmp_path):
    import pandas as pd

    camp = tmp_path / "campaign"
    shutil.copytree(SAMPLE, camp)
    runs = sorted(p.parent for p in camp.glob("*/*/adcs.log"))
    (runs[0] / "run.toml").write_text("track = = broken\n")
    tacho = runs[1] / "tacho.log"
    body = tacho.read_bytes().split(b"\n", 1)[1]
    tacho.write_bytes(b"# " + b"x" * 1_000_000 + b"\r\n" + body)       # a 1 MB header
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), *SKIP])
    _no_traceback(res)
    assert res.exit_code == 1, res.output                               # that run fails
    assert "run.toml" in res.output and "unreadable" in res.output
    runs_csv = pd.read_csv(out / "runs.csv", dtype=str).fillna("")
    assert runs_csv["warnings"].str.contains("run.toml unreadable").any()
    assert runs_csv["error"].str.len().max() < 2000, runs_csv["error"].str.len().max()
    assert len(res.output) < 20_000


def test_last_line_of_defence_for_every_command(tmp_path, monkeypatch):
    """What a command does not handle ends in one bounded line and exit 2 (an OSError
    names its file); Ctrl-C in simulate says what is left behind and exits 130."""
    import errno

    import trispec.simulator as sim

    def boom(*a, **k):
        raise RuntimeError("deep inside: " + "x" * 5000)

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "f.log"))

    def ctrl_c(*a, **k):
        raise KeyboardInterrupt

    for func, code, words in ((boom, 2, "deep inside"), (full, 2, "No space left"),
                              (ctrl_c, 130, "incomplete campaign")):
        monkeypatch.setattr(sim, "simulate_campaign", func)
        res = CliRunner().invoke(cli, ["simulate", str(tmp_path / "s"), "-q"])
        _no_traceback(res)
        assert res.exit_code == code and words in res.output, res.output
        assert max(len(ln) for ln in res.output.splitlines()) < 700, res.output
    monkeypatch.setattr(sim, "simulate_campaign", full)
    assert str(tmp_path / "f.log") in CliRunner().invoke(
        cli, ["simulate", str(tmp_path / "s"), "-q"]).output
