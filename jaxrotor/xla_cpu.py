"""XLA:CPU setting that compiles each time-stepping loop into one kernel (set at import).

Since JAX 0.4.32 XLA:CPU runs the body of a ``while`` loop (``lax.scan``) as a sequence of thunks,
one per fusion, each with a fixed dispatch cost. One RK4 step of this model is 30–70 such fusions
on arrays of 2 to 16 elements, so dispatch, not arithmetic, set its cost: removing every ``exp``
and ``log`` of the contact law from the step changed nothing measurable. XLA's small-while-loop
pass compiles a whole loop into a single kernel when the bytes the loop touches stay under
``xla_cpu_small_while_loop_byte_threshold`` (1 kB by default, below the EHL table alone).
jaxrotor raises that threshold to 1 GB — every loop qualifies — which took one trajectory of the
EHL model from 4.1–7.1 to 1.7–2.2 µs per step on this project's CPU (``benchmarks/step_time.py``,
fine table; the same trajectory to 1e-10, ``tests/test_xla_cpu.py``). The option affects
XLA:CPU only.

The option reaches XLA through the ``XLA_FLAGS`` environment variable, read when JAX first starts
its backend, so it is added at ``import jaxrotor``:

- unless ``XLA_FLAGS`` already holds ``--xla_backend_extra_options`` (yours are kept as they are;
  put ``xla_cpu_small_while_loop_byte_threshold=1000000000`` among them to keep the speed, or
  ``=1024``, XLA's default, to switch this off);
- with a warning instead when JAX's backend was started before ``import jaxrotor`` (it is too late
  then: import jaxrotor first, or set the option in ``XLA_FLAGS`` yourself).

It applies to every JAX CPU computation of the process, which keep their results up to rounding.
"""

from __future__ import annotations

import os
import warnings

OPTION = "xla_cpu_small_while_loop_byte_threshold"
THRESHOLD_BYTES = 1_000_000_000
FLAG = f"--xla_backend_extra_options={OPTION}={THRESHOLD_BYTES}"


def _backend_started() -> bool:
    try:
        from jax._src import xla_bridge
    except ImportError:  # pragma: no cover - a JAX without this private module
        return False
    started = getattr(xla_bridge, "backends_are_initialized", None)
    return bool(started()) if started is not None else False


def add_loop_kernel_flag(environ=os.environ) -> bool:
    """Append :data:`FLAG` to ``environ["XLA_FLAGS"]``; True if it was added.

    Leaves ``XLA_FLAGS`` alone when it already sets backend extra options, and warns (adding
    nothing) when the JAX backend is already running."""
    flags = environ.get("XLA_FLAGS", "")
    if "xla_backend_extra_options" in flags:
        return False
    if _backend_started():
        import jax

        if jax.default_backend() != "cpu":  # the option is for XLA:CPU only
            return False
        warnings.warn(
            "jaxrotor was imported after JAX started its backend, so XLA:CPU runs each time step "
            f"as many small kernels (2-3x slower on a CPU). Import jaxrotor first, or set "
            f"XLA_FLAGS={FLAG!r} before JAX starts.", RuntimeWarning, stacklevel=3)
        return False
    environ["XLA_FLAGS"] = f"{flags} {FLAG}".strip()
    return True
