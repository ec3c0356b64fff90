"""`pfcs batch --scheduler` under faults (issue 17), on a real ``dask.distributed``
LocalCluster of two worker processes: a worker killed (SIGKILL) in the middle of the batch,
and a corrupt file among good ones. Every recording ends in the table exactly once --
segmented (its task retried elsewhere) or reported failed with its reason -- never lost or
duplicated, and the good ones have the local run's segments.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import threading
import time

import numpy as np
import pytest

from pfcs import cli
from pfcs.batch import segment_many

distributed = pytest.importorskip("distributed", reason='dask.distributed is not installed (pip install "pfcs[dask]")')

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs POSIX signals")

N_GOOD = 6
T = 120_000  # about a second per recording with the default warp


def _files(tmp_path):
    rng = np.random.default_rng(3)
    runs = tmp_path / "runs"
    runs.mkdir()
    for i in range(N_GOOD):
        np.save(runs / f"rec{i}.npy", np.cumsum(rng.standard_normal((T, 3)), axis=0))
    (runs / "rec_corrupt.npy").write_bytes(b"\x93NUMPY\x01\x00 this is not an array")
    base = np.cumsum(rng.standard_normal((2000, 3)), axis=0)
    subs = []
    for name, a in (("a", 100), ("b", 700), ("c", 1500)):
        np.save(tmp_path / f"{name}.npy", base[a:a + 60])
        subs += ["-s", f"{name}={tmp_path / f'{name}.npy'}"]
    return runs, subs


def test_a_worker_killed_mid_batch_and_a_corrupt_file(tmp_path, capsys):
    from distributed import Client, LocalCluster

    runs, subs = _files(tmp_path)
    out, summary = tmp_path / "segments.csv", tmp_path / "summary.json"
    argv = ["batch", str(runs), *subs, "--keep-going", "--no-progress", "--out", str(out), "--summary", str(summary)]
    codes: list = []
    started = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        pids = client.run(os.getpid)
        batch = threading.Thread(target=lambda: codes.append(cli.main(argv + ["--scheduler", cluster.scheduler_address])))
        batch.start()
        killed = None
        while killed is None and batch.is_alive() and time.perf_counter() - started < 60:
            busy = [w for w, keys in client.processing().items() if any("pfcs-segment" in str(k) for k in keys)]
            if busy:
                time.sleep(0.3)  # in the middle of a recording
                killed = busy[0]
                os.kill(pids[killed], signal.SIGKILL)
            time.sleep(0.02)
        batch.join(timeout=120)
        assert not batch.is_alive(), "the batch hung after the worker was killed"
        # the nanny started a new worker process in place of the killed one
        assert pids[killed] not in client.run(os.getpid).values()
    assert killed is not None, "no task was seen running"
    assert time.perf_counter() - started < 90
    assert codes == [1]  # one recording failed (the corrupt one): exit status 1
    err = capsys.readouterr().err

    rows = json.loads(summary.read_text())["summary"]
    names = [os.path.basename(r["demo"]) for r in rows]
    want = sorted([f"rec{i}.npy" for i in range(N_GOOD)] + ["rec_corrupt.npy"])
    assert sorted(names) == want  # every recording exactly once: none lost, none twice
    errors = {os.path.basename(r["demo"]): r["error"] for r in rows if r["error"]}
    assert list(errors) == ["rec_corrupt.npy"], errors  # the killed worker's task was retried
    assert "rec_corrupt.npy" in err and errors["rec_corrupt.npy"].split(":")[0].endswith("Error")

    # The good recordings' segments are the local run's, each once.
    good = sorted(str(runs / f"rec{i}.npy") for i in range(N_GOOD))
    opts = [(n, str(tmp_path / f"{n}.npy")) for n in "abc"]
    local = segment_many(good, {n: np.load(p) for n, p in opts}, progress=False).to_records()
    with open(out) as f:
        table = list(csv.DictReader(f))
    key = lambda r: (os.path.basename(r["demo"]), int(r["segment"]))  # noqa: E731
    got = sorted((key(r), r["label"], int(r["start"]), int(r["stop"])) for r in table if "corrupt" not in r["demo"])
    ref = sorted((key(r), str(r["label"]), int(r["start"]), int(r["stop"])) for r in local)
    assert got == ref
    assert len({key(r) for r in table}) == len(table)  # no row twice
