"""Process-wide JAX set-up, made by the caller, never at import.

Importing jaxrotor changes no global state. Four switches set the process up for this model;
each is a plain function, called once before the first JAX computation (the ``jaxrotor``
command, the test suite's ``conftest.py``, the notebooks' first cell and the benchmarks call
:func:`setup`, which makes them all; ``use_cpu_cores`` only when asked):

- :func:`enable_x64`: float64, which the contact law and long phases need;
- :func:`use_cpu_cores`: one XLA:CPU host device per core (a single XLA:CPU device runs this
  model on one core; sweeps and the study spread their cases over the devices);
- :func:`enable_loop_kernels`: the XLA:CPU option that compiles each time-stepping loop into one
  kernel;
- :func:`enable_compilation_cache`: JAX's persistent compilation cache in the user's cache folder,
  so that a second run of the same command loads its compiled programs instead of compiling them
  again (the ``jaxrotor`` command turns it on unless ``--no-compile-cache`` is given).

Why the loop option. Since JAX 0.4.32 XLA:CPU runs the body of a ``while`` loop (``lax.scan``) as a
sequence of thunks, one per fusion, each with a fixed dispatch cost. One RK4 step of this model is
30-70 such fusions on arrays of 2-16 numbers, so dispatch, not arithmetic, sets its cost. XLA's
small-while-loop pass compiles a whole loop into a single kernel when the bytes it touches stay
under ``xla_cpu_small_while_loop_byte_threshold`` (1 kB by default, less than the EHL table
alone); :data:`LOOP_FLAG` raises it to 1 GB. Measured on this project's 2-core CPU
(``python benchmarks/step_time.py``, see BENCHMARKS.md): one trajectory of the paper's EHL model
runs :data:`LOOP_KERNEL_SPEEDUP` faster per step, with the same trajectory to 1e-10
(``tests/test_runtime.py``). The option reaches XLA only through the ``XLA_FLAGS`` environment
variable, read once when JAX starts its backend, and JAX cannot set it per ``jit`` (its
``compiler_options`` refuse this map-valued field), hence a process-wide call. It affects XLA:CPU
computations only, which keep their results up to rounding.

Example:

>>> import jaxrotor
>>> jaxrotor.runtime.LOOP_FLAG
'--xla_backend_extra_options=xla_cpu_small_while_loop_byte_threshold=1000000000'
"""

from __future__ import annotations

import functools
import os
import warnings
from collections.abc import MutableMapping
from pathlib import Path

import jax

from jaxrotor.errors import ParameterError

LOOP_OPTION = "xla_cpu_small_while_loop_byte_threshold"
LOOP_THRESHOLD_BYTES = 1_000_000_000
LOOP_FLAG = f"--xla_backend_extra_options={LOOP_OPTION}={LOOP_THRESHOLD_BYTES}"
# measured by benchmarks/step_time.py: the paper's EHL law (fine table) over the three layouts
LOOP_KERNEL_SPEEDUP = "2.5-3.6x"
# a concrete simulation at least this long on a CPU without the option warns (~1 s of steps)
LONG_RUN_STEPS = 500_000


def enable_x64() -> None:
    """Switch JAX to float64 (``jax_enable_x64``). The model needs it: contact approaches of
    micrometres against stiffnesses of 1e10 N/m^1.5, and shaft phases over millions of steps."""
    jax.config.update("jax_enable_x64", True)


def _backend_started() -> bool:
    """Whether JAX has started its backends (best effort: a private JAX function; False when a
    JAX version lacks it)."""
    try:
        from jax._src import xla_bridge
    except ImportError:  # pragma: no cover - a JAX without this module
        return False
    started = getattr(xla_bridge, "backends_are_initialized", None)
    return bool(started()) if started is not None else False


def use_cpu_cores(n: int | None = None) -> int | None:
    """Give XLA:CPU ``n`` host devices (default: one per core) so that work placed on different
    devices runs in parallel.

    Returns the count set, or None when nothing was changed: ``XLA_FLAGS`` already sets
    ``--xla_force_host_platform_device_count``, or the backend has started (the devices it has
    are then used). ``n`` must be a positive integer.
    """
    if n is not None and (not isinstance(n, int) or isinstance(n, bool) or n < 1):
        raise ParameterError(f"use_cpu_cores: n = {n!r}; allowed: a positive integer or None")
    if "xla_force_host_platform_device_count" in os.environ.get("XLA_FLAGS", ""):
        return None
    count = int(n or os.cpu_count() or 1)
    try:
        jax.config.update("jax_num_cpu_devices", count)
    except RuntimeError:  # the backend is running already (e.g. an in-process caller)
        return None
    return count


def enable_loop_kernels(environ: MutableMapping[str, str] | None = None) -> bool:
    """Add :data:`LOOP_FLAG` to ``XLA_FLAGS`` (one XLA:CPU kernel per time-stepping loop).

    Call it before the first JAX computation. Returns True if the flag was added. Leaves
    ``XLA_FLAGS`` alone when it already sets ``--xla_backend_extra_options`` (yours are kept: put
    ``xla_cpu_small_while_loop_byte_threshold=1000000000`` among them, or ``=1024``, XLA's
    default, to keep the thunk loop). If JAX's backend has already started, the flag is still
    added (child processes inherit it) but cannot apply to this process: a warning says so.
    The option is for XLA:CPU; on a machine with a GPU it applies to the host's computations.
    """
    env = os.environ if environ is None else environ
    flags = env.get("XLA_FLAGS", "")
    if "xla_backend_extra_options" in flags:
        return False
    env["XLA_FLAGS"] = f"{flags} {LOOP_FLAG}".strip()
    if _backend_started():
        warnings.warn(
            "jaxrotor.runtime.enable_loop_kernels() was called after JAX started its backend: the "
            "XLA:CPU option applies to child processes only, and this process runs each time step "
            f"as many small kernels ({LOOP_KERNEL_SPEEDUP} slower on a CPU). Call it first, before "
            "any JAX computation.",
            RuntimeWarning,
            stacklevel=2,
        )
    return True


@functools.cache
def loop_kernels_active() -> bool:
    """Whether XLA:CPU compiles a time-stepping loop of this process into one kernel.

    Measured, not guessed from flags: a small ``lax.scan`` whose carry (16 kB) exceeds XLA's
    default threshold is compiled for the CPU and its optimised HLO inspected. Starts the backend.
    """
    import jax.numpy as jnp

    def body(carry, _):
        return carry * 0.5 + 1.0, None

    def loop(x):
        return jax.lax.scan(body, x, None, length=64)[0]

    cpu = jax.devices("cpu")[0]
    x = jax.device_put(
        jnp.zeros(2048, jnp.float64 if jax.config.read("jax_enable_x64") else jnp.float32), cpu
    )
    text = jax.jit(loop).lower(x).compile().as_text() or ""
    entry = text[text.find("ENTRY") :]
    return 'xla_cpu_small_call="true"' in entry


@functools.cache
def _warn_slow_loops_once() -> None:
    warnings.warn(
        "this CPU simulation runs each RK4 step as many small XLA kernels: call "
        "jaxrotor.runtime.enable_loop_kernels() (or jaxrotor.runtime.setup()) before the first JAX "
        f"computation for {LOOP_KERNEL_SPEEDUP} faster steps (benchmarks/step_time.py)",
        RuntimeWarning,
        stacklevel=4,
    )


def warn_if_slow_loops(steps: int, platform: str) -> None:
    """Warn once per process when a run of ``steps`` RK4 steps on ``platform`` ('cpu', 'gpu', ...)
    is long and the loop option is not in effect."""
    if platform == "cpu" and steps >= LONG_RUN_STEPS and not loop_kernels_active():
        _warn_slow_loops_once()


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/jaxrotor/jax`` (``~/.cache/jaxrotor/jax`` by default)."""
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(root) / "jaxrotor" / "jax"


def enable_compilation_cache(path: str | os.PathLike | None = None) -> Path | None:
    """Keep compiled programs in JAX's persistent cache at ``path`` (default
    :func:`default_cache_dir`), every program however fast it compiled.

    Returns the folder, or None if it cannot be created or written (the cache is then left off:
    a cache is an optimisation, never a reason to fail). JAX keys the entries by the program, the
    JAX and XLA versions and the compile options, so a changed option never reuses a stale one.
    """
    folder = Path(path) if path is not None else default_cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError:
        return None
    jax.config.update("jax_compilation_cache_dir", str(folder))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return folder


def setup(
    *,
    x64: bool = True,
    loop_kernels: bool = True,
    cpu_devices: int | None = None,
    spread_cores: bool = False,
    compilation_cache: bool | str | os.PathLike = False,
) -> None:
    """The set-up of the ``jaxrotor`` command: float64, the loop option and, with
    ``spread_cores`` (or a ``cpu_devices`` count), one XLA:CPU device per core;
    ``compilation_cache`` (True: the default folder, or a folder) turns on JAX's persistent
    compilation cache.

    Call it first, before any JAX computation.
    """
    if loop_kernels:
        enable_loop_kernels()
    if spread_cores or cpu_devices is not None:
        use_cpu_cores(cpu_devices)
    if x64:
        enable_x64()
    if compilation_cache is not False:
        enable_compilation_cache(None if compilation_cache is True else compilation_cache)
