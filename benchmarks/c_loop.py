"""Build and call the hand-written C loop (benchmarks/c_loop.c) through ctypes.

The library is compiled when first needed, with the system C compiler (``cc``, override with
``$CC``) and :data:`FLAGS`, into a temporary folder keyed by the source's and the flags' hash.
Benchmarks only.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from jaxrotor.model.contact import GUESS_XI

SOURCE = Path(__file__).with_name("c_loop.c")
# -ffinite-math-only -fno-signed-zeros -fno-trapping-math let fmin/fmax become vector min/max
# (no reassociation: the arithmetic keeps its order, the trajectory its digits); 512-bit vectors
# put one bearing's 8 balls in one register; exp and log come from libmvec.
FLAGS = [
    "-O3",
    "-march=native",
    "-mprefer-vector-width=512",
    "-fno-math-errno",
    "-ffinite-math-only",
    "-fno-signed-zeros",
    "-fno-trapping-math",
    "-fopenmp",
    "-shared",
    "-fPIC",
]


def build() -> Path:
    """The compiled library's path (compiled now if the source or flags changed)."""
    text = SOURCE.read_bytes()
    key = hashlib.sha256(text + " ".join(FLAGS).encode()).hexdigest()[:16]
    folder = Path(tempfile.gettempdir()) / "jaxrotor-c-loop"
    folder.mkdir(exist_ok=True)
    lib = folder / f"c_loop-{key}.so"
    if not lib.exists():
        cc = os.environ.get("CC", "cc")
        tmp = folder / f".c_loop-{key}-{os.getpid()}.so"
        subprocess.run([cc, *FLAGS, str(SOURCE), "-o", str(tmp), "-lmvec", "-lm"], check=True)
        tmp.replace(lib)
    return lib


_LIB = None


def _lib():
    global _LIB
    if _LIB is None:
        lib = ctypes.CDLL(str(build()))
        dp = ctypes.POINTER(ctypes.c_double)
        lib.integrate.argtypes = [
            dp,
            dp,
            ctypes.c_double,
            ctypes.c_int,
            ctypes.c_long,
            ctypes.c_long,
            ctypes.c_double,
        ]
        lib.integrate.restype = ctypes.c_int
        lib.integrate_batch.argtypes = [
            dp,
            dp,
            ctypes.c_double,
            ctypes.c_int,
            ctypes.c_int,
            ctypes.c_int,
            ctypes.c_long,
            ctypes.c_double,
        ]
        lib.integrate_batch.restype = ctypes.c_int
        _LIB = lib
    return _LIB


def _ptr(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def integrate(y0, c, first_step: int, n_steps: int, dt: float) -> np.ndarray:
    """RK4 from step index ``first_step``; the final state (as numba_model.integrate)."""
    y = np.ascontiguousarray(y0, dtype=float).copy()
    c = np.ascontiguousarray(c, dtype=float)
    if _lib().integrate(_ptr(y), _ptr(c), GUESS_XI[0], y.size, first_step, n_steps, dt) != 0:
        raise ValueError("the C loop handles the fine EHL table or the dry law, <= 32 balls")
    return y


def integrate_batch(y0s, cs, n_steps: int, dt: float) -> np.ndarray:
    """One trajectory per row over the OpenMP threads ($OMP_NUM_THREADS); the final states."""
    ys = np.ascontiguousarray(y0s, dtype=float).copy()
    cs = np.ascontiguousarray(cs, dtype=float)
    b, dim = ys.shape
    code = _lib().integrate_batch(_ptr(ys), _ptr(cs), GUESS_XI[0], b, dim, cs.shape[1], n_steps, dt)
    if code != 0:
        raise ValueError("the C loop handles the fine EHL table or the dry law, <= 32 balls")
    return ys
