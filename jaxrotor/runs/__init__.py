"""Runs of a machine in time: one run (:mod:`.simulate`), sweeps over speeds and parameters
(:mod:`.sweeps`: vmap, sharding, resume; :mod:`.distributed`: Dask clusters), run-ups through
speed (:mod:`.runup`) and the jump between attractors (:mod:`.jump`)."""

from jaxrotor._lazy import submodules

__getattr__ = submodules(__name__)
