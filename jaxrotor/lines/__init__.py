"""Line estimation: the spectral lines of a record (:mod:`.analysis`: spectra, envelope, labels
of the fault frequencies n·f_i ± m·f) and their amplitudes fitted with uncertainties on the
lattice of line frequencies (:mod:`.lattice`)."""

from jaxrotor._lazy import submodules

__getattr__ = submodules(__name__)
