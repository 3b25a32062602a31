"""A user's own machine gets what the paper's rig gets (issue 33): the 24-element rotor of
examples/machines/two_6208_damped.toml (two catalogue 6208 bearings, a damper under the faulty
one, an inner-race defect) run by ``jaxrotor simulate --machine``; the command-line model flags
as edits of a loaded machine; each support's own run checks."""

import json
from pathlib import Path

import numpy as np
import pytest

import jaxrotor
from jaxrotor.cli import main
from jaxrotor.lines import analysis
from jaxrotor.model import catalogue, machine_file, machines
from jaxrotor.model import machine as mc

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "machines"
USER = EXAMPLES / "two_6208_damped.toml"


def test_the_user_machine_file_is_a_reduced_24_element_rotor_on_two_6208():
    m = machine_file.load(USER)
    assert len(m.elements) == 24 and m.kept_modes > 0  # reduce_below_hz was read
    names = mc.support_names(m)
    assert names == ("free_end", "drive_end", "damper")
    bearings = [s for s in m.supports if s.defect_kinds() is not None]
    sized = catalogue.geometry("6208")
    for s in bearings:  # the catalogue's geometry
        assert float(s.bearing.ball_diameter) == pytest.approx(sized["ball_diameter"])
        assert float(s.bearing.pitch_diameter) == pytest.approx(sized["pitch_diameter"])
        assert s.bearing.n_balls == sized["n_balls"]
    assert [s.defect_kinds() for s in bearings] == [(), ("inner",)]


def test_an_estimated_catalogue_geometry_warns_where_it_is_used():
    """The 6208's internal geometry is estimated (makers' values are not held here): loading a
    machine that takes it from the catalogue warns, naming the bearing and what to give; the
    6205's, sourced (the CWRU data's), does not; a file that gives its own geometry does not."""
    import tomllib
    import warnings

    assert catalogue.estimated_warning("6205") is None
    assert "estimated" in (catalogue.estimated_warning("6208") or "")
    with pytest.warns(UserWarning, match=r"bearing 6208: its internal geometry .* estimated") as w:
        machine_file.load(USER)
    assert {r.filename for r in w} == {__file__}  # the warning names the caller's line
    doc = tomllib.loads(USER.read_text())
    for table in doc["bearing"]:  # the geometry given (here the estimate's own values)
        table.update(n_balls=10, ball_diameter=0.0118, pitch_diameter=0.06)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        machine_file.from_dict(doc, str(USER))


def test_simulate_on_the_user_machine_writes_the_plots_and_labels_its_bearings_lines(tmp_path):
    """The run's peaks in the faulty bearing's node are named from that bearing's geometry: each
    labelled line lies at its frequency for the 6208 (not the paper's bearing), and the summary
    has the paper run's sections (units, diagnostics, warnings, frequencies by bearing)."""
    out = tmp_path / "run"
    flags = ["--transient-seconds", "0.05", "--record", "0.3", "--quiet"]
    assert main(["simulate", "--machine", str(USER), *flags, "--out", str(out)]) == 0
    for name in ("spectrum.png", "time_frequency.png", "orbit.png"):
        assert (out / name).stat().st_size > 10_000
    summary = json.loads((out / "summary.json").read_text())
    peaks = summary["peaks"]
    assert peaks["bearing"] == {"node12_y": "drive_end", "node24_y": "drive_end"}
    drive_end = machine_file.load(USER).supports[1].bearing
    paper_bearing = jaxrotor.paper_parameters().bearing
    labelled = [p for p in peaks["node24_y"] if p["label"]]
    assert any("f_i" in p["label"] for p in labelled), labelled
    for p in labelled:
        own = float(analysis.line_frequency(p["label"], drive_end, 100.0))
        other = float(analysis.line_frequency(p["label"], paper_bearing, 100.0))
        assert p["frequency_hz"] == pytest.approx(own, rel=1e-9)
        assert p["field_label"] == analysis.parse_line(p["label"]).field_label
        if "f_i" in p["label"]:
            assert abs(own - other) > 1.0  # the 6208's BPFI, not the paper bearing's
    freqs = summary["characteristic_frequencies_hz"]
    assert freqs["bearing"] == "drive_end" and set(freqs["by_bearing"]) == {"free_end", "drive_end"}
    assert summary["channels"]["node24_y"]["unit"] == "m"
    assert summary["channels"]["node24_vtheta_x"]["unit"] == "rad/s"
    assert summary["channels"]["drive_end_fy"]["unit"] == "N"
    assert summary["channels"]["journal_eccentricity_ratio"]["unit"] == "-"
    diag = summary["diagnostics"]
    assert 0 < diag["max_eccentricity_ratio"] < 1 and diag["max_ball_load"] > 0
    assert summary["warnings"] == [] and summary["machine"]["file"] == str(USER)
    data = np.load(out / "result.npz")
    assert {"node24_y", "node24_vy", "drive_end_fx", "damper_fy"} <= set(data.files)


def test_sweep_on_the_user_machine_edits_its_defect_width_and_writes_each_waterfall(
    tmp_path, capsys
):
    """``sweep --machine`` with ``--defect-widths`` runs the batched sweep on the 24-element
    machine: each case's parameters carry its width at the faulty bearing's defect, its peaks
    are named at the 6208's lines, and each width gets its waterfall; a machine without a
    defect refuses the flag, naming it."""
    out = tmp_path / "sweep"
    flags = ["--transient-seconds", "0.01", "--record", "0.05", "--speeds", "300,400"]
    widths = ["--defect-widths", "2e-3"]  # the file's is 1 mm
    assert main(["sweep", "--machine", str(USER), *flags, *widths, "--out", str(out)]) == 0
    drive_end = machine_file.load(USER).supports[1].bearing
    for width in (2e-3,):
        assert (out / f"waterfall_machine_L{width * 1e3:g}mm_map.png").stat().st_size > 10_000
        for speed in (300, 400):
            stem = f"machine_speed-{speed}_defect.width-{width:g}"
            case = json.loads((out / "cases" / f"{stem}.json").read_text())
            assert case["status"] == "ok"
            assert case["parameters"]["supports.1.defects.0.width"]["value"] == width
            named = [p for p in case["peaks"]["node24_y"] if p["label"]]
            assert any("f_i" in p["label"] for p in named)
            for p in named:
                own = float(analysis.line_frequency(p["label"], drive_end, speed))
                assert p["frequency_hz"] == pytest.approx(own, rel=1e-9)
    bare = ["--machine", str(EXAMPLES / "friswell_5_9_1.toml"), *flags, *widths]
    capsys.readouterr()
    assert main(["sweep", *bare, "--out", str(tmp_path / "bare")]) == 2
    assert "--defect-widths with --machine" in capsys.readouterr().err


def test_peaks_are_named_on_a_machine_whose_leaves_are_arrays():
    """A machine with JAX-array leaves (as a design or jaxrotor.replace leaves it) gets its
    peaks and frequencies named by bearing: supports are matched by identity, not by hash."""
    import jax.numpy as jnp

    from jaxrotor.cli.simulate import frequencies_table, peak_table

    path = "supports.1.bearing.radial_clearance"
    m = jaxrotor.replace(machines.paper(), path, jnp.asarray(5e-6))
    assert frequencies_table(m, 100.0)["bearing"] == "bearing_b"
    t = np.arange(2000) * 1e-4
    x = 1e-6 * np.sin(2 * np.pi * 15.9 * t)
    table = peak_table(m, {"disk_y": x, "station_b_y": x}, t, 1e4, 100.0)
    assert table["bearing"] == {"disk_y": "bearing_b", "station_b_y": "bearing_b"}


def test_model_flags_edit_a_loaded_machine_and_layout_flags_are_refused(tmp_path, capsys):
    """--contact-law and --defect-width change every ball bearing's law and every defect's width
    of the file; --sfd (the paper's damper placement) is refused beside --machine, and --film on
    a machine without a damper names what is missing."""
    from jaxrotor.cli import parser
    from jaxrotor.cli.simulate import machine_from_args

    def machine_of(*flags):
        argv = ["simulate", "--machine", str(USER), *flags]
        args = parser().parse_args(argv)
        args.argv = argv
        return machine_from_args(args)

    m, params = machine_of("--contact-law", "hertz", "--defect-width", "2e-3")
    assert params is None
    rolling = [s for s in m.supports if s.defect_kinds() is not None]
    assert {s.bearing.contact_law for s in rolling} == {"hertz"}
    assert [float(d.width) for s in rolling for d in s.defects] == [2e-3]
    untouched, _ = machine_of()
    assert {s.bearing.contact_law for s in untouched.supports if s.defect_kinds() is not None} == {
        "ehl"
    }
    assert main(["simulate", "--machine", str(USER), "--sfd", "A", "--quiet"]) == 2
    assert "--sfd with --machine" in capsys.readouterr().err
    bare = EXAMPLES / "paper.toml"  # no damper
    assert main(["simulate", "--machine", str(bare), "--film", "full", "--quiet"]) == 2
    assert "--film with --machine" in capsys.readouterr().err


def test_a_machine_start_beyond_its_damper_clearance_names_the_damper():
    """A user machine's journal given at 1.05 c_s: refused before any step, naming the damper
    (its support's start check), as the paper's rig is."""
    m = machines.paper(sfd_location="B")
    named = dataclasses_replace_name(m, "squeeze")
    n = len(mc.coordinate_names(named))
    state = np.zeros(2 * n)
    state[mc.coordinate_names(named).index("journal_y")] = -1.05 * 80e-6
    with pytest.raises(jaxrotor.errors.InvalidStart, match=r"journal of squeeze at eps = 1.050"):
        jaxrotor.simulate(
            named, 100.0, transient_seconds=0.0, record_seconds=0.01, initial_state=state
        )


def dataclasses_replace_name(machine, name: str):
    """``machine`` with its damper renamed ``name``."""
    import dataclasses

    supports = tuple(
        dataclasses.replace(s, name=name) if s.has_film else s for s in machine.supports
    )
    return dataclasses.replace(machine, supports=supports)
