"""Process set-up (jaxrotor.runtime): nothing at import; the loop option, when asked for, makes
each time-stepping loop one XLA:CPU kernel with the same trajectory; a long run without it warns
once."""

import json
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

from jaxrotor import runtime


def _clean_env(xla_flags=None):
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    if xla_flags is not None:
        env["XLA_FLAGS"] = xla_flags
    return env


def _run(code, xla_flags=None):
    out = subprocess.run(
        [sys.executable, "-c", code],
        env=_clean_env(xla_flags),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1]), out.stderr


_IMPORT = r"""
import json, os, jax, jaxrotor, jaxrotor.study, jaxrotor.cli
print(json.dumps(dict(flags=os.environ.get("XLA_FLAGS"), x64=bool(jax.config.jax_enable_x64))))
"""


@pytest.mark.parametrize("flags", [None, "--xla_force_host_platform_device_count=2"])
def test_import_changes_no_global_state(flags):
    state, _ = _run(_IMPORT, flags)
    assert state == {"flags": flags, "x64": False}


# 2 000 RK4 steps of the paper's case (SFD on B, EHL fine table): whether the compiled loop is
# one kernel, what loop_kernels_active() measures, and the final state
_PROBE = r"""
import json, os, sys, jax, jaxrotor
if sys.argv[1] == "on":
    jaxrotor.runtime.enable_loop_kernels()
jaxrotor.runtime.enable_x64()
from jaxrotor.runs.simulate import _build_model_jit, _initial_jit, _run_chunk
p = jaxrotor.paper_parameters(sfd_location="B", defect_width=1e-3, ehl_table="fine")
model = _build_model_jit(p, 100.0)  # the one model of the paper's rig
y = _initial_jit(model, "equilibrium")
run = jax.jit(_run_chunk, static_argnums=(3, 4, 5))
text = run.lower(model, y, 0, 1e-5, 200, 10).compile().as_text()
entry = text[text.index("ENTRY"):]
entry = entry[:entry.index("\n}")]  # the top level: a while loop of thunks, or one call
y_end, _ = run(model, y, 0, 1e-5, 200, 10)
print(json.dumps(dict(flags=os.environ.get("XLA_FLAGS", ""),
                      one_kernel='xla_cpu_small_call="true"' in entry and " while(" not in entry,
                      active=jaxrotor.runtime.loop_kernels_active(),
                      state=[float(v) for v in y_end])))
"""


def test_loop_kernels_make_one_kernel_with_the_same_trajectory():
    fast, _ = _run(_PROBE.replace("sys.argv[1]", '"on"'))
    assert runtime.LOOP_FLAG in fast["flags"] and fast["one_kernel"] and fast["active"]
    slow, _ = _run(_PROBE.replace("sys.argv[1]", '"off"'))
    assert slow["flags"] == "" and not slow["one_kernel"] and not slow["active"]
    # the user's own extra options win: XLA's default threshold (1 kB) keeps the thunk loop
    mine, _ = _run(
        _PROBE.replace("sys.argv[1]", '"on"'),
        f"--xla_backend_extra_options={runtime.LOOP_OPTION}=1024",
    )
    assert runtime.LOOP_FLAG not in mine["flags"] and not mine["one_kernel"]
    a, b = np.array(fast["state"]), np.array(slow["state"])
    scale = np.abs(a).reshape(2, -1).max(axis=1).repeat(a.size // 2)  # positions | velocities
    np.testing.assert_array_less(np.abs(a - b), 1e-10 * scale)


def test_flag_added_once_and_never_over_the_users_options(monkeypatch):
    monkeypatch.setattr(runtime, "_backend_started", lambda: False)
    env = {"XLA_FLAGS": "--xla_force_host_platform_device_count=2"}
    assert runtime.enable_loop_kernels(env)
    assert env["XLA_FLAGS"] == f"--xla_force_host_platform_device_count=2 {runtime.LOOP_FLAG}"
    assert not runtime.enable_loop_kernels(env)  # already there
    assert env["XLA_FLAGS"].count("xla_backend_extra_options") == 1
    mine = {"XLA_FLAGS": f"--xla_backend_extra_options={runtime.LOOP_OPTION}=1"}
    assert not runtime.enable_loop_kernels(mine)
    assert mine["XLA_FLAGS"].endswith("=1")
    empty = {}
    assert runtime.enable_loop_kernels(empty) and empty["XLA_FLAGS"] == runtime.LOOP_FLAG


def test_too_late_warns_but_still_sets_the_flag_for_child_processes(monkeypatch):
    monkeypatch.setattr(runtime, "_backend_started", lambda: True)
    env = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert runtime.enable_loop_kernels(env)
    assert env == {"XLA_FLAGS": runtime.LOOP_FLAG}
    assert len(caught) == 1 and "enable_loop_kernels() was called after" in str(caught[0].message)


_LONG_RUN = r"""
import json, warnings, jaxrotor
jaxrotor.runtime.enable_x64()          # and no enable_loop_kernels()
jaxrotor.runtime.LONG_RUN_STEPS = 1000  # make these short runs count as long
p = jaxrotor.paper_parameters()
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    for _ in range(2):
        jaxrotor.simulate(p, 100.0, transient_seconds=0.0, record_seconds=0.02)
print(json.dumps([str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]))
"""


def test_a_long_cpu_run_without_the_option_warns_once_naming_the_call():
    messages, _ = _run(_LONG_RUN)
    assert len(messages) == 1, messages
    assert "jaxrotor.runtime.enable_loop_kernels()" in messages[0]
    assert runtime.LOOP_KERNEL_SPEEDUP in messages[0]
    # with the option (this test process has it, conftest.py): no warning
    assert runtime.loop_kernels_active()


def test_use_cpu_cores_rejects_bad_counts():
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="use_cpu_cores"):
            runtime.use_cpu_cores(bad)  # pyright: ignore[reportArgumentType]
