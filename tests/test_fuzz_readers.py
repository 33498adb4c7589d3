"""Hostile input at scale: the log readers fuzzed with hypothesis (fixed seed, bounded).

Random truncation, garbage bytes, wrong column counts, reversed and duplicated time
stamps and huge values: the reader never crashes, never invents data (every accepted
row is, field by field, a line of the file), counts every line it refuses; and the
pipeline rejects a run with too much damage with the reason instead of crashing.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from trispec.ingest.readers import LOG_COLUMNS, read_log

KINDS = sorted(LOG_COLUMNS)


def _clean_lines(kind: str, n: int, rng: np.random.Generator) -> list[bytes]:
    lines = []
    t0 = np.datetime64("2008-10-14T23:15:07", "us")
    for i in range(n):
        t = (t0 + np.timedelta64(int(i * 1000 + rng.integers(0, 200)), "us")).astype(str)
        vals = []
        for _, vk in LOG_COLUMNS[kind]:
            if vk == "uint32":
                vals.append(str(int(rng.integers(0, 2**32))))
            elif vk == "int":
                vals.append(str(int(rng.integers(0, 3))))
            else:
                vals.append(f"{rng.normal():.4f}")
        lines.append((t + "Z\t" + "\t".join(vals)).encode())
    return lines


mutation = st.sampled_from(["garbage", "truncate", "drop_field", "extra_field", "swap",
                            "duplicate", "huge", "empty", "binary_tail"])


@seed(20261212)
@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from(KINDS), n=st.integers(1, 60),
       muts=st.lists(st.tuples(mutation, st.integers(0, 10_000), st.binary(max_size=20)),
                     max_size=12),
       header=st.booleans(), crlf=st.booleans(), cut=st.integers(0, 50))
def test_reader_never_crashes_and_never_invents(tmp_path_factory, kind, n, muts, header, crlf,
                                                cut):
    rng = np.random.default_rng(n)
    lines = _clean_lines(kind, n, rng)
    for op, pos, junk in muts:
        i = pos % len(lines)
        if op == "garbage":
            lines[i] = junk or b"\xff"
        elif op == "truncate":
            lines[i] = lines[i][: max(1, len(lines[i]) - 1 - pos % 8)]
        elif op == "drop_field":
            lines[i] = lines[i].rsplit(b"\t", 1)[0]
        elif op == "extra_field":
            lines[i] += b"\t1"
        elif op == "swap" and len(lines) > 1:
            j = (i + 1) % len(lines)
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "huge":
            head, _, rest = lines[i].partition(b"\t")
            lines[i] = head + b"\t" + b"9" * (40 + pos % 400) + (b"\t" + rest.split(b"\t", 1)[1]
                                                              if b"\t" in rest else b"")
        elif op == "empty":
            lines[i] = b""
        elif op == "binary_tail":
            lines[i] += junk
    eol = b"\r\n" if crlf else b"\n"
    cols = ["utc"] + [c for c, _ in LOG_COLUMNS[kind]]
    body = ([("# " + "\t".join(cols)).encode()] if header else []) + lines
    data = eol.join(body) + eol
    data = data[: len(data) - cut] if cut < len(data) else data
    p = tmp_path_factory.mktemp("fz") / "x.log"
    p.write_bytes(data)

    t = read_log(p, kind)  # must not raise

    file_lines = data.split(b"\n")
    data_lines = t.n_lines - int(t.has_header)
    # every line is accepted, refused, or blank/comment: nothing counted twice
    assert len(t) + t.bad.count <= data_lines
    for k in range(len(t)):
        raw = file_lines[t.line[k] - 1].rstrip(b"\r").split(b"\t")
        stamp = np.datetime64(raw[0][:-1].decode(), "ns").astype(np.int64)
        assert t.utc_ns[k] == stamp
        for (name, _), field in zip(LOG_COLUMNS[kind], raw[1:], strict=True):
            v = t.values[name][k]
            if field:
                assert float(field) == v or (np.isnan(v) and not field)
    assert all(np.isfinite(t.values[name]).all() or vk == "float_or_empty"
               for name, vk in LOG_COLUMNS[kind])


def test_too_much_damage_rejects_the_run_with_the_reason(tmp_path):
    from click.testing import CliRunner
    import pandas as pd

    from conftest import make_campaign
    from trispec.cli import cli

    sim = make_campaign(tmp_path / "sim", seed=4, nights=1, runs_per_night=2, duration_s=20.0,
                        realities="none", video=False)
    run = sorted(p.parent for p in sim.campaign_dir.rglob("adcs.log"))[0]
    raw = bytearray((run / "counters.log").read_bytes())
    rng = np.random.default_rng(1)
    idx = rng.integers(0, len(raw), len(raw) // 20)
    raw_arr = np.frombuffer(bytes(raw), np.uint8).copy()
    raw_arr[idx] = rng.integers(0, 256, len(idx))
    (run / "counters.log").write_bytes(raw_arr.tobytes())
    res = CliRunner().invoke(cli, ["run", str(sim.campaign_dir), "-o", str(tmp_path / "o"),
                                   "-q"])
    assert res.exit_code == 1
    runs = pd.read_csv(tmp_path / "o" / "runs.csv", dtype=str).fillna("")
    bad = runs[runs["run"] == run.name].iloc[0]
    assert bad["status"] == "failed" and "counters.log, line" in bad["error"]
    assert (runs[runs["run"] != run.name]["status"] == "ok").all()
