"""Measurements: recordings read with their sample rate (:mod:`.records`), the defect named
from envelope spectra (:mod:`.diagnosis`) and the model run beside the measurement
(:mod:`.diagnosis_model`)."""

from jaxrotor._lazy import submodules

__getattr__ = submodules(__name__)
