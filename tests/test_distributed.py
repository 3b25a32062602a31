"""Dask distributed as the sweep engine (jaxrotor.runs.distributed): a LocalCluster of two
one-thread worker processes gives the in-process sweep's results; a worker killed mid-task loses
nothing and writes nothing twice; the command's case files match the run without a cluster, and
resume."""

import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

import jaxrotor
from jaxrotor.runs import distributed as D

SPEEDS = [90.0, 100.0, 110.0, 120.0, 130.0, 140.0, 150.0, 160.0]
SWEEP = {
    "leaves": {"defect.width": [1e-3]},
    "batch_size": 2,
    "transient_seconds": 0.02,
    "record_seconds": 0.05,
}


@pytest.fixture(scope="module")
def client():
    with D.connect("local", workers=2) as c:
        yield c


@pytest.fixture(scope="module")
def reference():
    return jaxrotor.sweep(jaxrotor.paper_parameters(sfd_location="B"), SPEEDS, **SWEEP)


def _same(out, ref):
    assert sorted(out) == sorted(ref)
    for key, (case, channels, diag, error) in ref.items():
        got = out[key]
        assert got[0] == case and got[3] == error == None  # noqa: E711
        for name, x in channels.items():
            np.testing.assert_array_equal(got[1][name], x)  # the same program on the same CPU
        assert got[2] == diag


def test_cluster_sweep_gives_the_in_process_results(client, reference):
    p = jaxrotor.paper_parameters(sfd_location="B")
    events = []
    out = D.cluster_sweep(client, p, SPEEDS, progress=events.append, **SWEEP)
    _same(out, reference)
    assert [e.cases_done for e in events] == [2, 4, 6, 8]
    assert all(e.workers == 2 and e.in_flight == 4 - e.batch for e in events)


def test_a_worker_killed_mid_task_loses_nothing(client, reference):
    p = jaxrotor.paper_parameters(sfd_location="B")
    pids = client.run(os.getpid)
    delivered, killed = [], []

    def on_batch(entries, protocol):
        delivered.extend(e[0].key for e in entries)
        if not killed:  # after the first batch: kill a worker that is running a batch
            busy = [w for w, tasks in client.processing().items() if tasks]
            assert busy, "no batch in flight to interrupt"
            os.kill(pids[busy[0]], signal.SIGKILL)
            killed.append(busy[0])

    out = D.cluster_sweep(client, p, SPEEDS, on_batch=on_batch, **SWEEP)
    assert killed
    assert sorted(delivered) == sorted(reference)  # every case once: nothing lost, none twice
    _same(out, reference)


def _sweep_cmd(out, *extra):
    return [
        sys.executable,
        "-m",
        "jaxrotor.cli",
        "sweep",
        "--speeds",
        "90:160:8",
        "--transient-seconds",
        "0.02",
        "--record",
        "0.15",
        "--batch-size",
        "2",
        "--sfd",
        "B",
        "--out",
        str(out),
        *extra,
    ]


def test_sweep_command_on_a_local_cluster_writes_the_same_cases(tmp_path):
    plain, cluster = tmp_path / "plain", tmp_path / "cluster"
    # without the cluster in this process (its compiled batch lands in the persistent cache that
    # the workers read), then on a cluster of two worker processes, as a user runs it
    from jaxrotor import cli

    assert cli.main(_sweep_cmd(plain)[3:]) == 0
    extra = ("--scheduler", "local", "--workers", "2")
    proc = subprocess.run(_sweep_cmd(cluster, *extra), capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "cluster: 2 worker(s)" in proc.stderr
    names = sorted(p.name for p in (plain / "cases").iterdir())
    assert names == sorted(p.name for p in (cluster / "cases").iterdir()) and len(names) == 16
    for name in names:
        if name.endswith(".npz"):
            a, b = np.load(plain / "cases" / name), np.load(cluster / "cases" / name)
            assert a.files == b.files
            for k in a.files:  # equal to rounding (the devices' split may differ)
                np.testing.assert_allclose(b[k], a[k], rtol=1e-9, atol=1e-12 * np.abs(a[k]).max())
        else:
            ja = json.loads((plain / "cases" / name).read_text())
            jb = json.loads((cluster / "cases" / name).read_text())
            assert ja["status"] == jb["status"] == "ok" and ja["parameters"] == jb["parameters"]
    # resume on the cluster: everything is found, nothing is computed again, and with nothing
    # left to run no cluster is started
    before = {p.name: p.stat().st_mtime_ns for p in (cluster / "cases").iterdir()}
    again = subprocess.run(
        _sweep_cmd(cluster, "--scheduler", "local", "--workers", "2"),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert again.returncode == 0, again.stderr[-2000:]
    assert "8 finished cases found, skipping them" in again.stderr
    assert "Dask scheduler" not in again.stderr
    assert before == {p.name: p.stat().st_mtime_ns for p in (cluster / "cases").iterdir()}


def test_study_cases_run_on_the_cluster(client):
    from jaxrotor import study

    cases = [study.Case("none", 100.0, 1e-3), study.Case("B", 150.0, 1e-3)]
    log: list[str] = []
    remote = study.Runner(True, log.append, client=client)
    remote.prefetch(cases)
    local = study.Runner(True, lambda s: None)
    local.prefetch(cases)
    for case in cases:
        np.testing.assert_array_equal(remote.runs[case].amps, local.runs[case].amps)
    assert sum("on the cluster" in line for line in log) == 2
