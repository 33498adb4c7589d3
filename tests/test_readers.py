"""Contract tests of the log readers (one parametrised test set over every kind)."""

from __future__ import annotations

import numpy as np
import pytest

from trispec.ingest.readers import LOG_COLUMNS, LogFormatError, MissingLogError, read_log

SAMPLE_VALUES = {
    "adcs": ["0.5", "-1.25e-3", "1.5"],
    "counters": ["4294967295", "17"],
    "tacho": ["123456", "12.345"],
    "gps": ["92500.12", "437600.50", "2", "0"],
    "frames": ["42"],
}


def _write(path, lines, eol="\r\n", header=True, kind="adcs", final_eol=True):
    cols = ["utc"] + [c for c, _ in LOG_COLUMNS[kind]]
    body = ([("# " + "\t".join(cols))] if header else []) + lines
    text = eol.join(body) + (eol if final_eol else "")
    path.write_bytes(text.encode("latin-1"))


def _line(kind, second, frac="123456"):
    return f"2008-10-14T23:15:{second:02d}.{frac}Z\t" + "\t".join(SAMPLE_VALUES[kind])


@pytest.mark.parametrize("kind", sorted(LOG_COLUMNS))
@pytest.mark.parametrize("eol", ["\r\n", "\n"])
@pytest.mark.parametrize("header", [True, False])
def test_reads_every_kind(tmp_path, kind, eol, header):
    p = tmp_path / "x.log"
    _write(p, [_line(kind, s) for s in range(5)], eol=eol, header=header, kind=kind)
    t = read_log(p, kind)
    assert len(t) == 5 and t.bad.count == 0
    assert t.has_header is header
    expected = np.datetime64("2008-10-14T23:15:00.123456").astype("datetime64[ns]").astype(
        np.int64)
    assert t.utc_ns[0] == expected
    assert np.all(np.diff(t.utc_ns) == 1_000_000_000)
    for (name, _), raw in zip(LOG_COLUMNS[kind], SAMPLE_VALUES[kind], strict=True):
        assert t.values[name][0] == pytest.approx(float(raw))
    assert list(t.line) == list(range(1 + header, 6 + header))


@pytest.mark.parametrize("kind", sorted(LOG_COLUMNS))
def test_bad_lines_are_refused_with_line_numbers(tmp_path, kind):
    p = tmp_path / "x.log"
    good = [_line(kind, s) for s in range(6)]
    lines = [good[0], "\xff\xfe garbage \x00", good[1],
             good[2].replace("2008-10-14T", "2008-10-14 "),  # malformed stamp
             good[3] + "\t7",                                 # one field too many
             good[4], good[5][:-1] + ("x" if kind != "gps" else "")]
    _write(p, lines, kind=kind, final_eol=False)
    t = read_log(p, kind)
    # line 1 is the header; refused: 3 (junk), 5 (stamp), 6 (fields), 8 (truncated)
    refused = sorted(ln for ln, _, _ in t.bad.examples)
    assert refused == [3, 5, 6, 8]
    assert dict(t.bad.by_reason) == {"fields": 2, "utc": 1, "truncated": 1}
    assert list(t.line) == [2, 4, 7]
    assert "first at line 3" in t.bad.summary()


@pytest.mark.parametrize("digits", range(1, 7))
def test_fraction_digits(tmp_path, digits):
    p = tmp_path / "x.log"
    frac = "123456"[:digits]
    _write(p, [_line("frames", 1, frac)], kind="frames")
    t = read_log(p, "frames")
    assert t.utc_ns[0] % 1_000_000_000 == int(frac.ljust(9, "0"))


def test_values_that_are_not_numbers(tmp_path):
    p = tmp_path / "x.log"
    _write(p, ["2008-10-14T23:15:00.1Z\t1.0\tnan?\t2", "2008-10-14T23:15:00.2Z\t1e999\t0\t2",
               "2008-10-14T23:15:00.3Z\t1.0\t0\t2"])
    t = read_log(p, "adcs")
    assert len(t) == 1 and t.bad.by_reason == {"value": 1, "range": 1}


def test_counter_out_of_32_bit_range(tmp_path):
    p = tmp_path / "c.log"
    _write(p, ["2008-10-14T23:15:00.1Z\t4294967296\t1", "2008-10-14T23:15:00.2Z\t-1\t1",
               "2008-10-14T23:15:00.3Z\t4294967295\t1"], kind="counters")
    t = read_log(p, "counters")
    assert list(t.values["wheel_pulses"]) == [4294967295]
    assert t.bad.count == 2


def test_gps_rd_fields_empty_only_without_fix(tmp_path):
    p = tmp_path / "g.log"
    _write(p, ["2008-10-14T23:15:00.1Z\t\t\t0\t0", "2008-10-14T23:15:00.2Z\t\t\t2\t0",
               "2008-10-14T23:15:00.3Z\t1.0\t2.0\t1\t1"], kind="gps")
    t = read_log(p, "gps")
    assert len(t) == 2 and np.isnan(t.values["rd_x_m"][0]) and t.bad.count == 1


def test_header_in_other_order_and_extra_column(tmp_path):
    p = tmp_path / "a.log"
    p.write_text("# utc\tfz_V\textra\tfx_V\tfy_V\n2008-10-14T23:15:00.1Z\t3\t9\t1\t2\n")
    t = read_log(p, "adcs")
    assert (t.values["fx_V"][0], t.values["fy_V"][0], t.values["fz_V"][0]) == (1, 2, 3)


def test_header_missing_column_names_file_and_line(tmp_path):
    p = tmp_path / "a.log"
    p.write_text("# utc\tfx_V\tfy_V\n")
    with pytest.raises(LogFormatError, match=r"a\.log, line 1: .*fz_V"):
        read_log(p, "adcs")


def test_missing_file(tmp_path):
    with pytest.raises(MissingLogError, match="not found"):
        read_log(tmp_path / "nope.log", "adcs")


def test_block_boundaries_do_not_change_the_result(tmp_path):
    p = tmp_path / "a.log"
    rng = np.random.default_rng(0)
    lines = [f"2008-10-14T23:15:{i // 1000:02d}.{i % 1000:03d}Z\t{v:.4f}\t0\t1.5"
             for i, v in enumerate(rng.normal(size=3000))]
    lines[1234] = "junk"
    _write(p, lines)
    whole = read_log(p, "adcs")
    small = read_log(p, "adcs", block_bytes=777)
    assert np.array_equal(whole.utc_ns, small.utc_ns)
    assert np.array_equal(whole.values["fx_V"], small.values["fx_V"])
    assert np.array_equal(whole.line, small.line)
    assert whole.bad.examples == small.bad.examples == [(1236, "fields", "junk")]


@pytest.mark.parametrize("fast", [True, False])
def test_negative_frame_numbers_are_refused(tmp_path, fast):
    """A frame number counts written frames: a negative one is refused as ``range``
    with its line number, by the fast and the line-exact path alike (issue 16.10)."""
    p = tmp_path / "1.log"
    p.write_text("# utc\tframe\n2008-10-14T22:58:15.932919Z\t0\n"
                 "2008-10-14T22:58:15.973049Z\t-1\n2008-10-14T22:58:16.013053Z\t2\n")
    tab = read_log(p, "frames", fast=fast)
    assert list(tab.values["frame"]) == [0, 2]
    assert tab.bad.count == 1 and min(tab.bad.examples)[0] == 3
    assert "range" in tab.bad.summary()
