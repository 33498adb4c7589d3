"""A table of hostile inputs and faults, each run through the CLI on a small simulated
campaign (issue 16).  Every case checks the guarantees that hold whatever the input:

* the documented exit code (0 all processed, 1 a run failed, 2 usage or campaign
  unusable) and no traceback;
* the raw campaign is byte-identical afterwards (never written to, never deleted);
* what was refused is said, naming the file (``runs.csv``, the console);
* messages are bounded in length;

and its own outcome.  The cases in detail are in ``tests/test_hostile_*.py``.
"""

from __future__ import annotations

import csv
import hashlib
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from conftest import make_campaign
from trispec.cli import cli

SKIP = ["--skip", "pictures,clips,mcap,report,rheology"]


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    root = tmp_path_factory.mktemp("hostile_table")
    sim = make_campaign(root, seed=3, nights=1, runs_per_night=2, duration_s=40.0,
                        realities="none", video=False)
    return sim.campaign_dir


def _digest(root: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        h.update(str(p.relative_to(root)).encode())
        if p.is_symlink():
            h.update(b"->" + str(p.readlink()).encode())
        elif p.is_file():
            h.update(p.read_bytes())
    return h.hexdigest()


def _runs(camp: Path) -> list[Path]:
    return sorted(p.parent for p in camp.glob("*/*/adcs.log"))


def _edit_stamps(path: Path, func) -> None:
    """Rewrite the UTC column of a log: ``func(t_ns: int64 array) -> int64 array``."""
    raw = path.read_bytes().split(b"\n")
    data = [i for i, ln in enumerate(raw) if ln and not ln.startswith(b"#")]
    stamps = np.array([raw[i].split(b"\t", 1)[0].rstrip(b"Z").decode() for i in data],
                      dtype="datetime64[ns]").astype(np.int64)
    new = func(stamps)
    for i, t in zip(data, new):
        text = np.datetime_as_string(np.int64(t).astype("datetime64[ns]"), unit="us") + "Z"
        raw[i] = text.encode() + b"\t" + raw[i].split(b"\t", 1)[1]
    path.write_bytes(b"\n".join(raw))


def _replace_line(path: Path, k: int, func) -> None:
    """Rewrite the k-th data line of a log (``func(fields: list[bytes]) -> list[bytes]``)."""
    raw = path.read_bytes().split(b"\n")
    data = [i for i, ln in enumerate(raw) if ln and not ln.startswith(b"#")]
    i = data[k]
    raw[i] = b"\t".join(func(raw[i].split(b"\t")))
    path.write_bytes(b"\n".join(raw))


# each case: (what it does to a copy of the campaign [returns extra CLI arguments],
#             exit code, words the console or runs.csv must hold)
def _stamp_1970(camp, tmp):
    _replace_line(_runs(camp)[0] / "adcs.log", 500, lambda f: [b"1970-01-01T00:00:00.000000Z",
                                                               *f[1:]])


def _impossible_date(camp, tmp):
    _replace_line(_runs(camp)[0] / "adcs.log", 300,
                  lambda f: [f[0][:5] + b"02-30" + f[0][10:], *f[1:]])


def _huge_volts(camp, tmp):
    _replace_line(_runs(camp)[0] / "adcs.log", 400, lambda f: [*f[:-1], b"1e308"])


def _gps_100_km_off(camp, tmp):
    _replace_line(_runs(camp)[0] / "wissel.gpslog", 100,
                  lambda f: [f[0], str(float(f[1]) + 1e5).encode(), *f[2:]])


def _degrees_in_rd(camp, tmp):
    _replace_line(_runs(camp)[0] / "wissel.gpslog", 100, lambda f: [f[0], b"4.52", b"52.01",
                                                                    *f[3:]])


def _negative_frames(camp, tmp):
    _replace_line(_runs(camp)[0] / "1.log", 50, lambda f: [f[0], b"-5"])


def _logs_do_not_overlap(camp, tmp):
    _edit_stamps(_runs(camp)[0] / "counters.log", lambda t: t + 3600 * 10**9)


def _clock_jumps_back(camp, tmp):
    run = _runs(camp)[0]
    for name in ("adcs.log", "counters.log", "tacho.log", "wissel.gpslog"):
        def back(t):
            at = t[0] + (t[-1] - t[0]) * 0.55
            return np.where(t > at, t - 10 * 10**9, t)
        _edit_stamps(run / name, back)


def _log_linked_outside(camp, tmp):
    secret = tmp / "secret.txt"
    secret.write_text("TOP-SECRET\n" * 3)
    log = _runs(camp)[0] / "tacho.log"
    log.unlink()
    log.symlink_to(secret)


def _run_linked_outside(camp, tmp):
    run = _runs(camp)[0]
    shutil.move(str(run), tmp / "moved")
    run.symlink_to(tmp / "moved", target_is_directory=True)


def _formula_run_name(camp, tmp):
    run = _runs(camp)[0]
    run.rename(run.parent / '=HYPERLINK("evil")')


def _huge_header(camp, tmp):
    log = _runs(camp)[0] / "tacho.log"
    log.write_bytes(b"# " + b"x" * 2_000_000 + b"\n" + log.read_bytes().split(b"\n", 1)[1])


def _duplicate_identity(camp, tmp):
    run = _runs(camp)[0]
    twin = camp / "siteB" / run.parent.name / run.name
    shutil.copytree(run, twin)


def _no_such_night(camp, tmp):
    return ["--night", "1999-*"]


def _zero_rate(camp, tmp):
    cfg = tmp / "bad.toml"
    cfg.write_text("fs_hz = 0\n")
    return ["--config", str(cfg)]


CASES = {
    "stamp in 1970": (_stamp_1970, 0, ["adcs.log", "line"]),
    "impossible date": (_impossible_date, 0, ["adcs.log", "line"]),
    "1e308 volts": (_huge_volts, 0, ["adcs.log", "V"]),
    "GPS fix 100 km off": (_gps_100_km_off, 0, ["wissel.gpslog"]),
    "degrees in RD columns": (_degrees_in_rd, 0, ["wissel.gpslog"]),
    "negative frame number": (_negative_frames, 0, ["1.log", "line"]),
    "logs not overlapping": (_logs_do_not_overlap, 0, ["counters.log", "do not overlap"]),
    "clock jumps back 10 s": (_clock_jumps_back, 0, ["clock jumped back"]),
    "log linked outside": (_log_linked_outside, 1, ["tacho.log", "symbolic link"]),
    "run linked outside": (_run_linked_outside, 0, ["outside the campaign"]),
    "formula in a run name": (_formula_run_name, 0, []),
    "2 MB header line": (_huge_header, 1, ["tacho.log", "more characters"]),
    "duplicate run identity": (_duplicate_identity, 2, ["same identity"]),
    "--night matching nothing": (_no_such_night, 2, ["no night"]),
    "fs_hz = 0": (_zero_rate, 2, ["fs_hz"]),
}


@pytest.mark.parametrize("name", list(CASES))
def test_hostile_case(small, tmp_path, name):
    mutate, code, words = CASES[name]
    camp = tmp_path / "campaign"
    shutil.copytree(small, camp, symlinks=True)
    extra = mutate(camp, tmp_path) or []
    before = _digest(camp)
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), "-q", *SKIP, *extra])
    said = res.output
    if (out / "runs.csv").is_file():
        said += (out / "runs.csv").read_text()
    assert "Traceback" not in res.output, res.output
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    assert res.exit_code == code, res.output
    assert _digest(camp) == before, "the raw campaign was changed"
    for w in words:
        assert w in said, (w, said[-3000:])
    assert max(map(len, res.output.splitlines() or [""])) < 2000, "unbounded message"
    assert "TOP-SECRET" not in said
    if code == 0:  # every CSV reads back row for row, no cell can run as a formula
        with open(out / "classifier.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
        assert rows, "no curve at all"
        for r in rows:
            assert not any(str(v).startswith(("=", "+", "@")) for v in r.values()), r
