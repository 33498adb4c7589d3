"""The local worker pool of :mod:`trispec.pipeline.executor`."""

from __future__ import annotations

import os

import pyarrow as pa

from trispec.pipeline.executor import mapper


def _arrow_threads(_):
    return pa.cpu_count(), os.getpid()


def test_pool_workers_share_the_cores_for_arrow():
    # each of N workers parses with its share of the cores, not with all of them
    before = pa.cpu_count()
    with mapper(2, None) as pmap:
        got = pmap(_arrow_threads, range(8))
    assert {n for n, _ in got} == {max(1, (os.cpu_count() or 1) // 2)}
    assert os.getpid() not in {pid for _, pid in got}     # ran in the workers
    assert pa.cpu_count() == before                         # the parent keeps its threads


def test_pool_workers_start_with_the_modules_of_a_run_imported():
    # in a fresh interpreter (this one may have imported pyproj already): the workers
    # are forked with pyproj loaded, so their first run does not import it
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from trispec.pipeline.executor import mapper\n"
        "def f(_):\n"
        "    return 'pyproj' in sys.modules\n"
        "if __name__ == '__main__':\n"
        "    assert 'pyproj' not in sys.modules\n"
        "    with mapper(2, None) as pmap:\n"
        "        print(all(pmap(f, range(4))))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip() == "True", out.stderr


def test_mapper_says_how_many_workers_share_the_tasks():
    with mapper(2, None) as pmap:
        assert pmap.workers == 2
    with mapper(1, None) as pmap:
        assert pmap is None
