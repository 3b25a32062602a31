"""Sweeps: batched equals single runs, no recompilation, failures isolated, resume after a kill,
sharded equals single-device."""

import json
import os
import random
import re
import signal
import subprocess
import sys
import time
from typing import Any

import jax
import numpy as np
import pytest

import jaxrotor
from jaxrotor.runs import sweeps as S

KW: dict[str, Any] = {"transient_seconds": 0.01, "record_seconds": 0.01}
CLEARANCE = {"damper.radial_clearance": [8e-5]}  # the paper's value, as a swept leaf


def test_batched_sweep_equals_single_runs_and_does_not_recompile(count_compilations):
    p = jaxrotor.paper_parameters(sfd_location="B")
    with count_compilations("_batched") as compiled:
        out = S.sweep(
            p, [80.0, 100.0, 120.0], leaves=CLEARANCE, batch_size=2, **KW
        )  # 2 batches, the second padded
    assert compiled.count == 1, "one compilation for every batch"
    proto = S.sweep_protocol([80.0, 100.0, 120.0], **KW)
    for _key, (case, channels, _diag, error) in out.items():
        assert error is None
        ref = jaxrotor.simulate(p, case.speed, protocol=proto)
        np.testing.assert_allclose(
            channels["station_b_y"], np.asarray(ref.channels["station_b_y"]), rtol=1e-12, atol=1e-18
        )
    # another call with the same shapes and other values: no new compilation
    events = []
    with count_compilations("_batched") as compiled:
        S.sweep(
            p,
            [90.0, 95.0],
            leaves={"damper.radial_clearance": [9e-5]},
            batch_size=2,
            progress=events.append,
            **KW,
        )
    assert compiled.count == 0
    assert [(e.batch, e.n_batches, e.cases_done, e.cases_total, e.failed) for e in events] == [
        (1, 1, 2, 2, 0)
    ]


def test_lanes_vmapped_or_one_after_another_agree():
    # the first test's sweep (lax.map one by one, CPU's default: its compiled program), then both
    # vmapped, then two groups of two vmapped (the third case padded)
    p = jaxrotor.paper_parameters(sfd_location="B")
    speeds = [80.0, 100.0, 120.0]
    runs = [
        S.sweep(p, speeds, leaves=CLEARANCE, batch_size=batch, lanes=lanes, **KW)
        for batch, lanes in ((2, 1), (2, None), (4, 2))
    ]
    assert S.default_lanes(jax.devices()) == 1  # CPU
    for key, (_, ref, _, _) in runs[0].items():
        for other in runs[1:]:
            np.testing.assert_allclose(
                other[key][1]["disk_y"], ref["disk_y"], rtol=1e-12, atol=1e-18
            )
    for bad in (0, 1.5):
        with pytest.raises(ValueError, match="lanes"):
            S.sweep(p, speeds, lanes=bad, **KW)  # pyright: ignore[reportArgumentType]


def test_a_diverging_case_is_recorded_and_the_rest_goes_on():
    p = jaxrotor.paper_parameters(sfd_location="B")
    out = S.sweep(
        p, [100.0], leaves={"damper.radial_clearance": [8e-5, 1.2e-5]}, batch_size=2, **KW
    )  # the program of the first test (the same leaf, protocol and batch size)
    ok = out["speed-100_damper.radial_clearance-8e-05"]
    bad = out["speed-100_damper.radial_clearance-1.2e-05"]
    assert ok[3] is None and np.all(np.isfinite(ok[1]["disk_y"]))
    assert bad[1] is None and ("non-finite" in bad[3] or "clearance" in bad[3])


def run_sweep(out, *extra, speeds="80:120:9"):
    return [
        sys.executable,
        "-m",
        "jaxrotor.cli",
        "sweep",
        "--speeds",
        speeds,
        "--defect-widths",
        "1e-3",
        "--sfd",
        "none",
        "--transient-seconds",
        "0.02",
        "--record",
        "0.5",
        "--batch-size",
        "1",
        "--cpu-devices",
        "1",
        "--out",
        str(out),
        *extra,
    ]


def _case_files(out):
    """{name: mtime} of the files of the finished cases: those whose .json (written last, the
    mark of a finished case) exists. A kill between a case's .npz and its .json leaves an
    unfinished case, which the next run computes again, as it should."""
    cases = out / "cases"
    finished = {p.name.removesuffix(".json") for p in cases.glob("*.json")}
    return {
        p.name: p.stat().st_mtime_ns
        for p in cases.glob("*")
        if p.suffix in (".json", ".npz") and p.name.rsplit(".", 1)[0] in finished
    }


def _kill_after(cmd, out, at_least, delay, sig=signal.SIGKILL):
    """Start ``cmd``, wait until ``at_least`` cases are written, then ``delay`` s more, and send
    ``sig``; returns the exit status, stderr and the seconds from the signal to the exit."""
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # as from a terminal: SIGINT not ignored even where this process ignores it (a shell's
        # background job, a pytest-xdist worker)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 300
    while time.time() < deadline and len(list((out / "cases").glob("*.json"))) < at_least:
        if proc.poll() is not None:
            break
        time.sleep(0.01)
    time.sleep(delay)
    proc.send_signal(sig)
    sent = time.time()
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err, time.time() - sent


def test_sweep_resumes_after_kills_at_random_points(tmp_path):
    """Killed (SIGKILL) three times at random points, then finished: every case is there and
    loads, nothing finished was computed or written again, and the stray temporaries are gone."""
    out = tmp_path / "sweep"
    rng = random.Random(12)
    seen: dict[str, int] = {}
    logs = []
    for _ in range(3):
        done_before = len(list((out / "cases").glob("*.json"))) if out.exists() else 0
        _, err, _ = _kill_after(run_sweep(out), out, done_before + 1, rng.uniform(0.0, 0.3))
        logs.append(err)
        # the run planned only the unfinished cases ("batch b/n (done/total cases") ...)
        planned = {int(m) for m in re.findall(r"batch \d+/\d+ \(\d+/(\d+) cases", err)}
        assert planned <= {9 - done_before}, (done_before, planned, err)
        now = _case_files(out)
        rewritten = sorted(name for name, t in seen.items() if now[name] != t)
        assert not rewritten, f"finished cases rewritten: {rewritten}; the runs said: {logs}"
        seen = now
    partial = sorted(n for n in seen if n.endswith(".json"))
    assert 3 <= len(partial) < 9, partial
    stray = out / "cases" / "none_speed-130.npz.abc123.tmp"  # as a kill mid-write leaves one
    stray.write_bytes(b"")
    done = subprocess.run(run_sweep(out), capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert f"{len(partial)} finished cases found, skipping them" in done.stderr
    assert not list(out.rglob("*.tmp")), "stray temporaries are removed on resume"
    final = _case_files(out)
    recomputed = sorted(name for name, t in seen.items() if final[name] != t)
    assert not recomputed, f"finished cases recomputed: {recomputed}"
    names = sorted(n for n in final if n.endswith(".json"))
    assert len(names) == 9 and set(partial) <= set(names)
    for name in names:
        meta = json.loads((out / "cases" / name).read_text())
        assert meta["status"] == "ok" and meta["protocol"]["record_s"] == 0.5
        assert meta["parameters"]["supports.1.defects.0.width"]["value"] == 1e-3
        assert meta["diagnostics"]["max_eccentricity_ratio"] is None  # no damper
        assert meta["diagnostics"]["finite"] is True
        assert meta["channels"]["disk_y"]["unit"] == "m" and meta["peaks"]["disk_y"]
        with np.load(out / "cases" / name.replace(".json", ".npz")) as data:
            assert data["disk_y"].shape == (5000,) and np.all(np.isfinite(data["disk_y"]))
    assert (out / "waterfall_none_L1mm.png").exists() and (out / "waterfall_none_L1mm.npz").exists()
    assert (out / "waterfall_none_L1mm_map.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "sig, code, word",
    [(signal.SIGINT, 130, "interrupted (Ctrl-C)"), (signal.SIGTERM, 143, "terminated (SIGTERM)")],
)
def test_sweep_interrupted_mid_batch_ends_at_once_and_keeps_what_finished(
    tmp_path, sig, code, word
):
    """Each case runs ~1e6 RK4 steps (3-6 s here); the signal comes 0.3 s into the second. The
    process ends without waiting for that batch (it used to wait in block_until_ready, then
    throw it away), keeps the first case, and says which cases finished."""
    out = tmp_path / "sweep"
    cmd = run_sweep(out, "--transient-seconds", "10", speeds="80:120:3")
    start = time.time()
    rc, err, after = _kill_after(cmd, out, 1, 0.3, sig)
    assert rc == code, err
    assert after < 2.0, f"{after:.1f} s from the signal to the exit ({time.time() - start:.0f} s)"
    lines = [line for line in err.splitlines() if word in line]
    assert len(lines) == 1 and "Traceback" not in err
    assert "1 of 3 cases finished (SFD none: 80 rad/s)" in lines[0], lines[0]
    assert "rerun the same command to resume" in lines[0] and str(out / "cases") in lines[0]
    assert "compiling, then running the first batch" in err
    assert len(list((out / "cases").glob("*.json"))) == 1


SHARD = r"""
import jax, numpy as np
import jaxrotor
jaxrotor.runtime.setup()
from jaxrotor.runs import sweeps as S
assert len(jax.devices()) == 4, jax.devices()
p = jaxrotor.paper_parameters(sfd_location="B")
kw = dict(transient_seconds=0.005, record_seconds=0.005, batch_size=4)
speeds = [80.0, 90.0, 100.0, 110.0]
a = S.sweep(p, speeds, devices=jax.devices(), **kw)
b = S.sweep(p, speeds, devices=jax.devices()[:1], **kw)
print(max(float(np.max(np.abs(a[k][1][c] - b[k][1][c])) / max(np.max(np.abs(b[k][1][c])), 1e-300))
          for k in a for c in a[k][1]))
"""


def test_sharded_and_single_device_sweeps_agree():
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=4")
    proc = subprocess.run(
        [sys.executable, "-c", SHARD], capture_output=True, text=True, env=env, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    # the same arithmetic, compiled per device count: agreement to rounding, not bit for bit
    assert float(proc.stdout.strip().splitlines()[-1]) < 1e-10  # measured 2e-12
