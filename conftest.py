"""Test set-up for the suite and the docstring examples: float64 and one XLA:CPU kernel per
time-stepping loop (``jaxrotor.runtime.setup``), made here, never at library import."""

import contextlib
import logging

import jax
import pytest

import jaxrotor

jaxrotor.runtime.setup()


class _CompileLog(logging.Handler):
    def __init__(self, name):
        super().__init__(logging.DEBUG)
        self.name_, self.count = name, 0

    def emit(self, record):
        if record.getMessage().startswith(f"Compiling jit({self.name_})"):
            self.count += 1


@contextlib.contextmanager
def _count_compilations(function_name: str):
    """Counts XLA compilations of the jitted function ``function_name`` inside the block, from
    JAX's own compile log (``jax.log_compiles``): ``with count(...) as c: ...; c.count``."""
    handler = _CompileLog(function_name)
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
