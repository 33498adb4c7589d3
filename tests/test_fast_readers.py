"""The readers' fast path against their line-exact path: identical tables, always.

``read_log(..., fast=True)`` parses clean blocks with pyarrow's CSV reader and gives a
block up to the line-exact path (``fast=False``) as soon as one of its lines is not one
the line-exact path accepts with the same values.  These tests compare the two on
simulated logs with every field reality, on fuzzed logs (hypothesis, fixed seed) with
sub-blocks small enough that fast and line-exact blocks mix, and on the two parsers'
rules themselves (stamps and floats).
"""

from __future__ import annotations

import re

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from conftest import make_campaign
from test_fuzz_readers import _clean_lines  # the fuzz tests' clean lines
from trispec.ingest import readers
from trispec.ingest.readers import LOG_COLUMNS, LogFormatError, decode_stamps, read_log

KINDS = sorted(LOG_COLUMNS)
FILES = {"adcs.log": "adcs", "counters.log": "counters", "tacho.log": "tacho",
         "wissel.gpslog": "gps", "1.log": "frames", "2.log": "frames", "3.log": "frames"}


def assert_same(fast, exact):
    """Both tables hold the same rows, values, stamps, line numbers and bad lines."""
    assert fast.n_lines == exact.n_lines and fast.has_header == exact.has_header
    assert np.array_equal(fast.utc_ns, exact.utc_ns)
    assert np.array_equal(fast.line, exact.line)
    assert fast.values.keys() == exact.values.keys()
    for k in exact.values:
        assert fast.values[k].dtype == exact.values[k].dtype, k
        assert np.array_equal(fast.values[k], exact.values[k], equal_nan=True), k
    assert fast.bad.count == exact.bad.count
    assert fast.bad.by_reason == exact.bad.by_reason
    assert fast.bad.examples == exact.bad.examples


@pytest.fixture(scope="module")
def real_logs(tmp_path_factory):
    root = tmp_path_factory.mktemp("fastsim")
    sim = make_campaign(root, seed=31, nights=1, runs_per_night=2, duration_s=60.0,
                        realities="all", video=False)
    return sorted(p.parent for p in sim.campaign_dir.rglob("adcs.log"))


@pytest.mark.parametrize("sub", [readers._SUB_BLOCK_BYTES, 4096])
def test_simulated_logs_with_every_reality(real_logs, monkeypatch, sub):
    monkeypatch.setattr(readers, "_SUB_BLOCK_BYTES", sub)
    n_bad = 0
    for run in real_logs:
        for name, kind in FILES.items():
            p = run / name
            if not p.exists():
                continue
            exact = read_log(p, kind, fast=False)
            assert_same(read_log(p, kind), exact)
            assert_same(read_log(p, kind, block_bytes=50_000), exact)
            n_bad += exact.bad.count
    assert n_bad > 0   # the realities hold bad lines: both paths met them


def test_fast_path_takes_clean_blocks(real_logs, monkeypatch):
    """The fast path really parses the clean blocks (else this file tests nothing)."""
    calls = {"fast": 0, "exact": 0}
    fast_block, parse_block = readers._fast_block, readers._parse_block

    def count_fast(*a):
        res = fast_block(*a)
        calls["fast"] += res is not None
        return res

    def count_exact(*a):
        calls["exact"] += 1
        return parse_block(*a)

    monkeypatch.setattr(readers, "_fast_block", count_fast)
    monkeypatch.setattr(readers, "_parse_block", count_exact)
    tab = read_log(real_logs[0] / "counters.log", "counters")
    assert calls["fast"] >= 1 and len(tab) > 1000


# -- fuzzed logs ---------------------------------------------------------------------

#: Field texts the line-exact path accepts or refuses, for the fast path to get right.
ODD_FIELDS = [b"+1.5", b"1.", b".5", b"-.5", b"1e5", b"1E+05", b"007", b"-0", b"+0", b"+5",
              b"nan", b"inf", b"-inf", b"1e999", b" 1", b"1 ", b"", b"0000000000000000001",
              b"4294967296", b"4294967295", b"-1", b"1_0", b"0x10", b"\"1\"", b"1\r2",
              b"\xc3\xa9", b"\x00", b"#"]
ODD_STAMPS = [b"2008-10-14T23:15:07Z", b"2008-10-14T23:15:07.123456789Z",
              b"2008-10-14T23:15:07.1234567890Z", b"2008-10-14 23:15:07.5Z",
              b"2008-10-14T23:15:07.5+00:00", b"2008-10-14T23:15Z", b"2008-10-14T23:15:07.Z",
              b"2008-02-30T00:00:00.5Z", b"2008-02-29T00:00:00.5Z", b"2100-01-01T00:00:00Z",
              b"1989-12-31T23:59:59.9Z", b"1990-01-01T00:00:00Z", b"2008-10-14T23:59:60Z",
              b"2008-10-14T24:00:00.1Z", b"2008-10-14t23:15:07.5Z", b"2008-10-14T23:15:07.5z",
              b"+2008-10-14T23:15:07Z", b"2008-1-14T23:15:07.55Z", b"2008-10-14T23:15:07,5Z"]

mutation = st.sampled_from(["garbage", "truncate", "drop_field", "extra_field", "duplicate",
                            "empty", "comment", "odd_field", "odd_stamp", "lone_cr",
                            "binary_tail"])


@seed(20261216)
@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from(KINDS), n=st.integers(1, 80),
       muts=st.lists(st.tuples(mutation, st.integers(0, 10_000), st.binary(max_size=12)),
                     max_size=8),
       header=st.booleans(), crlf=st.booleans(), cut=st.integers(0, 30),
       sub=st.sampled_from([64, 300, 1 << 20]))
def test_fuzzed_logs_fast_equals_exact(tmp_path_factory, kind, n, muts, header, crlf, cut,
                                       sub):
    rng = np.random.default_rng(n)
    lines = _clean_lines(kind, n, rng)
    for op, pos, junk in muts:
        i = pos % len(lines)
        fields = lines[i].split(b"\t")
        if op == "garbage":
            lines[i] = junk or b"\xff"
        elif op == "truncate":
            lines[i] = lines[i][: max(1, len(lines[i]) - 1 - pos % 8)]
        elif op == "drop_field":
            lines[i] = lines[i].rsplit(b"\t", 1)[0]
        elif op == "extra_field":
            lines[i] += b"\t1"
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "empty":
            lines[i] = b""
        elif op == "comment":
            lines[i] = b"# " + lines[i]
        elif op == "odd_field" and len(fields) > 1:
            fields[1 + pos % (len(fields) - 1)] = ODD_FIELDS[pos % len(ODD_FIELDS)]
            lines[i] = b"\t".join(fields)
        elif op == "odd_stamp":
            fields[0] = ODD_STAMPS[pos % len(ODD_STAMPS)]
            lines[i] = b"\t".join(fields)
        elif op == "lone_cr":
            lines[i] = lines[i] + b"\r" + lines[(i + 1) % len(lines)]
        elif op == "binary_tail":
            lines[i] += junk
    eol = b"\r\n" if crlf else b"\n"
    cols = ["utc"] + [c for c, _ in LOG_COLUMNS[kind]]
    body = ([("# " + "\t".join(cols)).encode()] if header else []) + lines
    data = eol.join(body) + eol
    data = data[: len(data) - cut] if cut < len(data) else data
    p = tmp_path_factory.mktemp("fzfast") / "x.log"
    p.write_bytes(data)
    old = readers._SUB_BLOCK_BYTES
    readers._SUB_BLOCK_BYTES = sub
    try:
        try:
            exact = read_log(p, kind, fast=False)
        except LogFormatError as exc:   # the header itself cut: the same error either way
            for kw in ({}, {"block_bytes": 97}):
                with pytest.raises(LogFormatError, match=re.escape(str(exc))):
                    read_log(p, kind, **kw)
            return
        assert_same(read_log(p, kind), exact)
        assert_same(read_log(p, kind, block_bytes=97), exact)
    finally:
        readers._SUB_BLOCK_BYTES = old


def test_odd_but_valid_fields_are_read_fast_and_alike(tmp_path, monkeypatch):
    """Lines the line-exact path accepts in unusual spellings: same values either way."""
    lines = ["2008-10-14T23:15:07Z\t+1.5\t1.\t.5",
             "2008-10-14T23:15:07.123456789Z\t-.5\t1e5\t1E+05",
             "2008-10-14T23:15:08.1Z\t007\t-0\t0.000"]
    p = tmp_path / "a.log"
    p.write_bytes(("\r\n".join(lines) + "\r\n").encode())
    exact = read_log(p, "adcs", fast=False)
    with monkeypatch.context() as m:   # the fast path alone reads this file
        m.setattr(readers, "_parse_block", lambda *a: pytest.fail("line-exact path used"))
        fast = read_log(p, "adcs")
    assert_same(fast, exact)
    assert len(fast) == 3 and fast.bad.count == 0
    assert list(fast.values["fx_V"]) == [1.5, -0.5, 7.0]


def test_plus_sign_in_an_integer_is_refused_not_a_crash(tmp_path):
    p = tmp_path / "1.log"
    p.write_bytes(b"2008-10-14T23:15:07.1Z\t+5\n2008-10-14T23:15:07.2Z\t6\n")
    for fast in (True, False):
        t = read_log(p, "frames", fast=fast)
        assert list(t.values["frame"]) == [6] and t.bad.by_reason == {"value": 1}


# -- the two parsers' rules ----------------------------------------------------------

def _mutated_stamps(rng, n):
    base = np.datetime64("2008-02-27T22:58:58", "us") + rng.integers(0, 4 * 86400 * 10**6, n)
    out = []
    alphabet = "0123456789-T:.Z +"
    for v in base:
        s = str(v)
        s = s[: 20 + int(rng.integers(-2, 7))].rstrip(".") + "Z" if rng.random() < 0.5 else s + "Z"
        s = list(s)
        for _ in range(int(rng.integers(0, 3))):
            i = int(rng.integers(0, len(s)))
            s[i] = alphabet[int(rng.integers(0, len(alphabet)))]
        out.append("".join(s))
    return out


def test_stamp_decoder_matches_the_line_exact_rules():
    rng = np.random.default_rng(5)
    stamps = _mutated_stamps(rng, 20000) + [s.decode() for s in ODD_STAMPS]
    arr = pa.array(stamps)
    ns_exact, ok_exact = readers._parse_utc_ns(arr)
    assert 0.2 < ok_exact.mean() < 0.9
    # one by one: the decoder gives a whole chunk up when one stamp is refused
    for s, ns, ok in zip(stamps, ns_exact, ok_exact, strict=True):
        got = decode_stamps(pa.array([s]))
        assert (got is not None) == bool(ok), s
        if ok:
            assert got[0] == ns, s
    good = [s for s, ok in zip(stamps, ok_exact, strict=True) if ok]
    assert np.array_equal(decode_stamps(pa.array(good)), ns_exact[ok_exact])


def _csv_float(s: str):
    """The value pyarrow's CSV reader makes of one float field, or None if it fails."""
    import pyarrow.csv as pacsv

    try:
        t = pacsv.read_csv(
            pa.BufferReader(("x\t" + s + "\n").encode()),
            read_options=pacsv.ReadOptions(column_names=["a", "b"]),
            parse_options=pacsv.ParseOptions(delimiter="\t", quote_char=False,
                                             ignore_empty_lines=False),
            convert_options=pacsv.ConvertOptions(
                column_types={"a": pa.string(), "b": pa.float64()}, null_values=[],
                strings_can_be_null=False))
    except pa.ArrowInvalid:
        return None
    return t.column(1)[0].as_py()


def test_arrow_accepts_as_finite_only_what_the_float_pattern_accepts():
    """The fast path's float rule: finite by Arrow (no spaces) implies :data:`_FLOAT_RE`,
    and the CSV reader's value is the cast's (the line-exact path's).
    """
    rng = np.random.default_rng(7)
    alphabet = list("0123456789.eE+-xXpPnaifINFdD_,") + ["inf", "nan", "Infinity", "0x"]
    strs = ["".join(rng.choice(alphabet, int(rng.integers(1, 8)))) for _ in range(4000)]
    pattern = re.compile(readers._FLOAT_RE)
    n_finite = 0
    for s in strs:
        try:
            v = pc.cast(pa.array([s]), pa.float64())[0].as_py()
        except pa.ArrowInvalid:
            v = None
        assert _csv_float(s) == v or (v != v and _csv_float(s) != _csv_float(s)), s
        if v is not None and np.isfinite(v):
            n_finite += 1
            assert pattern.match(s), s
    assert n_finite > 200
