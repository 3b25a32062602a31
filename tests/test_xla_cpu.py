"""The XLA:CPU loop option set at import (jaxrotor.xla_cpu)."""

import json
import os
import subprocess
import sys
import warnings

import numpy as np

from jaxrotor import xla_cpu

# 2 000 RK4 steps of the paper's case (SFD on B, EHL fine table); prints whether the compiled
# loop is one kernel, and the final state
_PROBE = r"""
import json, os, jaxrotor, jax
jax.config.update("jax_enable_x64", True)
from jaxrotor import rotor
from jaxrotor.simulate import _run_chunk
p = jaxrotor.paper_parameters(sfd_location="B", defect_width=1e-3, ehl_table="fine")
model = jaxrotor.build_model(p, 100.0)
q, _ = jaxrotor.static_equilibrium(model)
y = rotor.state_from_positions(q)
run = jax.jit(_run_chunk, static_argnums=(3, 4, 5))
text = run.lower(model, y, 0, 1e-5, 200, 10).compile().as_text()
entry = text[text.index("ENTRY"):]
entry = entry[:entry.index("\n}")]  # the top level: a while loop of thunks, or one call
y_end, _ = run(model, y, 0, 1e-5, 200, 10)
print(json.dumps(dict(flags=os.environ.get("XLA_FLAGS", ""),
                      one_kernel='xla_cpu_small_call="true"' in entry and " while(" not in entry,
                      state=[float(v) for v in y_end])))
"""


def _probe(xla_flags):
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    if xla_flags is not None:
        env["XLA_FLAGS"] = xla_flags
    out = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True,
                         timeout=300, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_makes_the_time_loop_one_kernel_with_the_same_trajectory():
    fast = _probe(None)
    assert xla_cpu.FLAG in fast["flags"] and fast["one_kernel"]
    # the user's own extra options win; XLA's default threshold (1 kB) leaves the loop as thunks
    default = _probe(f"--xla_backend_extra_options={xla_cpu.OPTION}=1024")
    assert xla_cpu.FLAG not in default["flags"] and not default["one_kernel"]
    a, b = np.array(fast["state"]), np.array(default["state"])
    scale = np.abs(a).reshape(2, -1).max(axis=1).repeat(a.size // 2)  # positions | velocities
    np.testing.assert_array_less(np.abs(a - b), 1e-10 * scale)


def test_flag_added_once_and_never_over_the_users_options(monkeypatch):
    monkeypatch.setattr(xla_cpu, "_backend_started", lambda: False)
    env = {"XLA_FLAGS": "--xla_force_host_platform_device_count=2"}
    assert xla_cpu.add_loop_kernel_flag(env)
    assert env["XLA_FLAGS"] == f"--xla_force_host_platform_device_count=2 {xla_cpu.FLAG}"
    assert not xla_cpu.add_loop_kernel_flag(env)  # already there
    assert env["XLA_FLAGS"].count("xla_backend_extra_options") == 1
    mine = {"XLA_FLAGS": "--xla_backend_extra_options=xla_cpu_small_while_loop_byte_threshold=1"}
    assert not xla_cpu.add_loop_kernel_flag(mine)
    assert mine["XLA_FLAGS"].endswith("=1")
    empty = {}
    assert xla_cpu.add_loop_kernel_flag(empty) and empty["XLA_FLAGS"] == xla_cpu.FLAG


def test_too_late_warns_and_changes_nothing(monkeypatch):
    monkeypatch.setattr(xla_cpu, "_backend_started", lambda: True)
    env = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert not xla_cpu.add_loop_kernel_flag(env)
    assert env == {}
    assert len(caught) == 1 and "XLA_FLAGS" in str(caught[0].message)
