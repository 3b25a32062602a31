"""The exception hierarchy (jaxrotor.errors): one base, a type that says what happened, and the
built-in each refines, raised where the library raises them."""

import numpy as np
import pytest

import jaxrotor
from jaxrotor import errors


def test_every_error_derives_from_the_base_and_its_builtin():
    for cls, builtin in (
        (errors.ParameterError, ValueError),
        (errors.RecordError, ValueError),
        (errors.CallError, TypeError),
        (errors.MissingExtra, ImportError),
        (errors.InvalidStart, ValueError),
        (errors.SimulationDiverged, RuntimeError),
        (errors.JournalAtClearance, ValueError),
    ):
        assert issubclass(cls, errors.JaxrotorError) and issubclass(cls, builtin), cls
    assert jaxrotor.ParameterError is errors.ParameterError
    assert jaxrotor.SimulationDiverged is errors.SimulationDiverged
    from jaxrotor.model.machine_file import MachineFileError

    assert issubclass(MachineFileError, errors.ParameterError)


def test_each_kind_of_failure_raises_its_type():
    p = jaxrotor.paper_parameters()
    with pytest.raises(errors.ParameterError, match="dt = -1"):
        jaxrotor.make_protocol(100.0, dt=-1.0)
    with pytest.raises(errors.CallError, match="progress"):
        jaxrotor.simulate(p, 100.0, transient_seconds=0.0, record_seconds=0.01, progress=3)
    with pytest.raises(errors.RecordError, match="no such file"):
        from jaxrotor.measurement.records import read_record

        read_record("/nonexistent/record.wav")
    from jaxrotor.measurement import diagnosis as dg

    with pytest.raises(errors.ParameterError, match="n_balls"):
        dg.fault_frequencies(25.0, 2, 0.006, 0.03)
    with pytest.raises(errors.ParameterError, match="no such parameter"):
        jaxrotor.replace(p, "damper.clearance", 1e-4)
    assert not issubclass(errors.InvalidStart, errors.SimulationDiverged)  # before any step
    np.testing.assert_equal(errors.InvalidStart("x", np.zeros(2)).state, np.zeros(2))
