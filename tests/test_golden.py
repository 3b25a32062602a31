"""Golden tier: short end-to-end runs against stored references (``tests/data/golden.npz``).

The references were computed by ``tests/data/regenerate_golden.py``; ``tests/data/README.md``
says when a change may move them. Tolerance: rtol 1e-10 of each array's largest magnitude
(positions near zero crossings have no meaningful relative error), far above the 1e-14-level
rounding differences a reordering of floating-point operations gives over these 2 500 steps, and far
below any change of the physics (a 1e-6 relative change of one parameter moves them by ~1e-6).
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"


def _regenerate_module():
    spec = importlib.util.spec_from_file_location(
        "regenerate_golden", DATA / "regenerate_golden.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def computed():
    return _regenerate_module().golden()


@pytest.fixture(scope="module")
def stored():
    with np.load(DATA / "golden.npz") as data:
        return {k: data[k] for k in data.files}


def test_golden_file_covers_every_computed_array(computed, stored):
    assert set(computed) == set(stored)


@pytest.mark.parametrize("key", sorted(np.load(DATA / "golden.npz").files))
def test_matches_golden(key, computed, stored):
    want, got = stored[key], computed[key]
    assert got.shape == want.shape, key
    scale = float(np.max(np.abs(want)))
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10 * scale, err_msg=key)
