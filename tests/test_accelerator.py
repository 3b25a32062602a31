"""The accelerator paths, where a GPU is present (skipped cleanly where not, as on the CPU-only
machines CI runs on): a run on the GPU equals the same run on the CPU in float64, and a vmapped
sweep batch (lanes=None, what a GPU wants) equals the one-after-another CPU sweep."""

import jax
import numpy as np
import pytest

import jaxrotor


def _gpus():
    try:
        return jax.devices("gpu")
    except RuntimeError:  # no GPU backend in this jaxlib, or no device
        return []


GPUS = _gpus()
needs_gpu = pytest.mark.skipif(not GPUS, reason="no GPU on this machine")
P = jaxrotor.paper_parameters(sfd_location="B")
PROTO = jaxrotor.make_protocol(100.0, transient_seconds=0.05, record_seconds=0.05)


@needs_gpu
def test_a_run_on_the_gpu_equals_the_cpu_run():
    with jax.default_device(jax.devices("cpu")[0]):
        cpu = jaxrotor.simulate(P, 100.0, protocol=PROTO)
    with jax.default_device(GPUS[0]):
        gpu = jaxrotor.simulate(P, 100.0, protocol=PROTO)
    for name, x in cpu.channels.items():
        y = np.asarray(gpu.channels[name])
        scale = np.max(np.abs(np.asarray(x)))
        np.testing.assert_allclose(y, np.asarray(x), atol=1e-9 * scale, rtol=0)


@needs_gpu
def test_a_vmapped_gpu_sweep_equals_the_cpu_sweep():
    speeds = [90.0, 100.0, 110.0, 120.0]
    kw = {"transient_seconds": 0.05, "record_seconds": 0.05, "batch_size": 4}
    cpu = jaxrotor.sweep(P, speeds, devices=jax.devices("cpu")[:1], lanes=1, **kw)
    gpu = jaxrotor.sweep(P, speeds, devices=GPUS[:1], lanes=None, **kw)
    for key, (_, channels, _, error) in cpu.items():
        assert error is None and gpu[key][3] is None
        for name, x in channels.items():
            scale = np.max(np.abs(x))
            np.testing.assert_allclose(gpu[key][1][name], x, atol=1e-9 * scale, rtol=0)
