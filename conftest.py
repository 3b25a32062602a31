"""Test set-up for the suite and the docstring examples: float64 and one XLA:CPU kernel per
time-stepping loop (``jaxrotor.runtime.setup``), made here, never at library import."""

import contextlib
import logging
import os
import shutil
import tempfile

# numpy's BLAS on one thread per process, before numpy loads, as the jaxrotor command does
# (jaxrotor.cli.BLAS_THREADS): the BLAS threads wait by spinning, beside XLA and two workers
for _var, _value in {"OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}.items():
    os.environ.setdefault(_var, _value)

import jax  # noqa: E402
import pytest  # noqa: E402

import jaxrotor  # noqa: E402

# One persistent compilation cache for the whole run, shared by the test processes (pytest-xdist
# workers inherit this environment), the jaxrotor commands the tests start (XDG_CACHE_HOME) and
# the notebooks' kernels (JAX_COMPILATION_CACHE_DIR): a program compiled once is read back by the
# others. A fresh folder per run (never the user's cache), kept by the first process that sets it.
_OWN_CACHE = "JAXROTOR_TEST_CACHE" not in os.environ  # this process made it: it removes it
_CACHE_ROOT = os.environ.setdefault(
    "JAXROTOR_TEST_CACHE", tempfile.mkdtemp(prefix="jaxrotor-test-cache-")
)
os.environ["XDG_CACHE_HOME"] = _CACHE_ROOT
_JAX_CACHE = os.path.join(_CACHE_ROOT, "jaxrotor", "jax")
os.environ["JAX_COMPILATION_CACHE_DIR"] = _JAX_CACHE
jaxrotor.runtime.setup(compilation_cache=_JAX_CACHE)


def pytest_unconfigure(config):
    """The run's cache folder goes with the run (the process that made it, after its workers)."""
    if _OWN_CACHE:
        shutil.rmtree(_CACHE_ROOT, ignore_errors=True)


class _CompileLog(logging.Handler):
    def __init__(self, names):
        super().__init__(logging.DEBUG)
        self.names, self.count, self.seen = names, 0, []

    def emit(self, record):
        message = record.getMessage()
        wanted = (f"Compiling jit({name})" for name in self.names) if self.names else ["Compiling "]
        if any(message.startswith(w) for w in wanted):
            self.count += 1
            self.seen.append(message.split(" with ")[0])


@contextlib.contextmanager
def _count_compilations(*function_names: str):
    """Counts XLA compilations of the jitted functions ``function_names`` (none given: of every
    program) inside the block, from JAX's own compile log (``jax.log_compiles``):
    ``with count(...) as c: ...; c.count``."""
    handler = _CompileLog(function_names)
    logger = logging.getLogger("jax")
    logger.addHandler(handler)
    try:
        with jax.log_compiles(True):
            yield handler
    finally:
        logger.removeHandler(handler)


@pytest.fixture
def count_compilations():
    return _count_compilations


# the files whose tests take longest start first, so that no worker is left with them at the end
SLOW_FILES = (
    "tests/test_study.py",
    "tests/test_identify.py",
    "tests/test_notebooks.py",
    "tests/test_distributed.py",
    "tests/test_sweep.py",
)


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (``--dist loadgroup``, pyproject.toml), the tests of a file that share a
    module-scoped fixture run on one worker, so that the fixture is computed once; the other
    tests go to whichever worker is free. :data:`SLOW_FILES` go first."""
    rank = {name: i for i, name in enumerate(SLOW_FILES)}
    items.sort(key=lambda item: rank.get(item.nodeid.split("::")[0], len(rank)))
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        defs = info.name2fixturedefs.values() if info is not None else ()
        if any(d.scope == "module" for group in defs for d in group):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))
