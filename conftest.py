"""Test set-up for the suite and the docstring examples: float64 and one XLA:CPU kernel per
time-stepping loop (``jaxrotor.runtime.setup``), made here, never at library import."""

import contextlib
import logging

import jax
import pytest

import jaxrotor

jaxrotor.runtime.setup()


class _CompileLog(logging.Handler):
    def __init__(self, names):
        super().__init__(logging.DEBUG)
        self.names, self.count, self.seen = names, 0, []

    def emit(self, record):
        message = record.getMessage()
        if any(message.startswith(f"Compiling jit({name})") for name in self.names):
            self.count += 1
            self.seen.append(message.split(" with ")[0])


@contextlib.contextmanager
def _count_compilations(*function_names: str):
    """Counts XLA compilations of the jitted functions ``function_names`` inside the block, from
    JAX's own compile log (``jax.log_compiles``): ``with count(...) as c: ...; c.count``."""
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
