"""The command on bad input and interruption: a one-line message naming the flag, its value and
what is allowed, exit status 2 (130 on Ctrl-C, 143 on SIGTERM), no traceback, no file left."""

import contextlib
import io
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

from jaxrotor import __version__, cli

# (subcommand and flags, the text the message must contain: the flag or parameter it names)
BAD_INPUTS = [
    (["simulate", "--speed", "1e5"], "speed = 100000 rad/s"),
    (["simulate", "--speed", "abc"], "--speed: 'abc' is not a number"),
    (["simulate", "--speed", "-3"], "--speed: '-3' is out of range"),
    (["simulate", "--speed", "inf"], "--speed: 'inf' is out of range"),
    (["simulate", "--speed", "nan"], "--speed: 'nan' is out of range"),
    (["simulate", "--n-balls", "100"], "bearing.n_balls = 100"),
    (["simulate", "--n-balls", "2"], "--n-balls: '2' is out of range"),
    (["simulate", "--n-balls", "2.5"], "--n-balls: '2.5' is not an integer"),
    (["simulate", "--record", "1e-6"], "--record = 1e-06 s"),
    (["simulate", "--record", "0"], "--record: '0' is out of range"),
    (["simulate", "--defect-width", "-1e-3"], "--defect-width: '-1e-3' is out of range"),
    (["simulate", "--defect-width", "0.02"], "defect.width = 0.02"),
    (["simulate", "--sfd", "C"], "--sfd: invalid choice: 'C'"),
    (["simulate", "--contact-law", "wet"], "--contact-law: invalid choice: 'wet'"),
    (["simulate", "--dt", "0"], "--dt: '0' is out of range"),
    (["simulate", "--dt", "1e-3", "--sample-rate", "1000"], "dt = 0.001 s"),
    (["simulate", "--sample-rate", "30000"], "sample_rate = 30000.0 Hz"),
    (["simulate", "--sample-rate", "3000"], "sample_rate = 3000.0 Hz"),
    (["simulate", "--speed", "2000", "--sample-rate", "5000"], "--sample-rate = 5000 Hz"),
    (["simulate", "--transient-periods", "-5"], "--transient-periods: '-5' is out of range"),
    (["simulate", "--transient-periods", "5", "--transient-seconds", "1"], "not allowed with"),
    (["simulate", "--bogus"], "unrecognized arguments: --bogus"),
    (["sweep", "--speeds", "abc"], "--speeds = 'abc'"),
    (["sweep", "--speeds", "50:100:0"], "--speeds = '50:100:0'"),
    (["sweep", "--speeds", "-5,10"], "--speeds = '-5,10'"),
    (["sweep", "--speeds", "50:100:3", "--channel", "foo"], "--channel = 'foo'"),
    (["sweep", "--speeds", "50:100:3", "--channel", "journal_x"], "--channel = 'journal_x'"),
    (["sweep", "--speeds", "50:100:3", "--sfd", "none,C"], "--sfd = 'none,C'"),
    (["sweep", "--speeds", "50:100:3", "--batch-size", "0"], "--batch-size: '0' is out of range"),
    (
        ["sweep", "--speeds", "50:100:3", "--defect-widths", "0.02"],
        "--defect-widths: supports.1.defects.0.width = 0.02 is out of range",
    ),
    (["sweep", "--speeds", "50:100:3", "--cpu-devices", "0"], "--cpu-devices: '0' is out of range"),
    (["sweep", "--speeds", "50:100:3", "--record", "0.01"], "--record = 0.01 s"),
    (["design", "--params", "clearance,mass"], "--params = 'clearance,mass'"),
    (["design", "--bounds", "clearance=1e-4"], "--bounds = 'clearance=1e-4'"),
    (["design", "--bounds", "clearance=2:1"], "--bounds = 'clearance=2:1'"),
    (["design", "--objective", "2g+f"], "--objective = '2g+f'"),
    (["design", "--speeds", "0"], "--speeds = '0'"),
    (["design", "--eccentricity-limit", "1.5"], "--eccentricity-limit = 1.5"),
    (["design", "--steps", "0"], "--steps: '0' is out of range"),
    (["reproduce", "--cpu-devices", "-1"], "--cpu-devices: '-1' is out of range"),
    (["reproduce", "--workers", "2"], "--workers = 2: allowed only with --scheduler local"),
    (["sweep", "--speeds", "50:100:3", "--workers", "2"], "--workers = 2: allowed only with"),
    (["modes", "--speed", "-1"], "--speed: '-1' is out of range"),
    (["modes", "--speed", "0"], "speed = 0 rad/s with a ball bearing whose contact_law is 'ehl'"),
    (["modes", "--sfd", "C"], "--sfd: invalid choice: 'C'"),
    (["simulate", "--film", "half"], "--film: invalid choice: 'half'"),
    (["campbell", "--speeds", "100"], "--speeds = '100'"),
    (["campbell", "--speeds", "300,200"], "--speeds = '300,200'"),
    (["campbell", "--speeds", "0:300:4"], "--speeds starts at 0 rad/s"),
    (["campbell", "--speeds", "100:300:4", "--channel", "foo"], "--channel = 'foo'"),
    (["runup", "--speeds", "abc", "--seconds", "1"], "--speeds = 'abc'"),
    (["runup", "--speeds", "100:100", "--seconds", "1"], "--speeds = '100:100'"),
    (["runup", "--speeds", "100:300", "--seconds", "0"], "--seconds: '0' is out of range"),
    (["runup", "--speeds", "100:300", "--seconds", "0.1"], "--seconds = 0.1"),
    (["runup", "--speeds", "100:3000", "--seconds", "1"], "dt = 1e-05 s at speed = 3000"),
    (["jump", "--mass", "-1"], "--mass: '-1' is out of range"),
    (["jump", "--speeds", "1,2"], "--speeds = '1,2'"),
    (["jump", "--attractor-speeds", "-5"], "--attractor-speeds = '-5'"),
    ([], "the following arguments are required: command"),
]


def _cli(args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "jaxrotor.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
        **kw,
    )


def _with_out(args, out):
    needs_out = args and args[0] in (
        "simulate",
        "sweep",
        "design",
        "reproduce",
        "campbell",
        "runup",
        "jump",
    )
    return [*args, "--out", str(out)] if needs_out else args


def _in_process(args) -> subprocess.CompletedProcess:
    """``jaxrotor ARGS`` called in this process (``jaxrotor.cli.main``), its output captured."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(args)
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


# The first bad input of each subcommand runs as a real process (the installed command, from
# interpreter start to exit status); the others call the same entry point in this process,
# which saves a JAX import per input.
def _subcommand(args) -> str:
    return args[0] if args else ""


AS_PROCESS = sorted(
    {_subcommand(a): i for i, (a, _) in reversed(list(enumerate(BAD_INPUTS)))}.values()
)


@pytest.fixture(scope="module")
def bad_input_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad")
    outs = [root / f"case{i}" / "out" for i in range(len(BAD_INPUTS))]
    argv = [_with_out(args, out) for (args, _), out in zip(BAD_INPUTS, outs, strict=True)]
    with ThreadPoolExecutor(max_workers=2) as pool:
        processes = dict(
            zip(AS_PROCESS, pool.map(_cli, [argv[i] for i in AS_PROCESS]), strict=True)
        )
    procs = [processes[i] if i in processes else _in_process(a) for i, a in enumerate(argv)]
    return procs, outs


def test_each_subcommand_is_checked_as_a_real_process():
    covered = [_subcommand(BAD_INPUTS[i][0]) for i in AS_PROCESS]
    assert sorted(covered) == sorted({_subcommand(a) for a, _ in BAD_INPUTS})


def test_there_are_at_least_thirty_bad_inputs():
    assert len(BAD_INPUTS) >= 30


@pytest.mark.parametrize(
    "i", range(len(BAD_INPUTS)), ids=[" ".join(a) or "(none)" for a, _ in BAD_INPUTS]
)
def test_bad_input_exits_2_with_one_line_naming_it(bad_input_runs, i):
    procs, outs = bad_input_runs
    proc, (args, named) = procs[i], BAD_INPUTS[i]
    assert proc.returncode == 2, (args, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert named in lines[0], lines[0]
    assert (
        "allowed" in lines[0]
        or "not allowed with" in lines[0]
        or "required" in lines[0]
        or "unrecognized" in lines[0]
    ), lines[0]
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert not outs[i].parent.exists(), "a failed run leaves no folder behind"


def test_out_that_is_a_file_or_cannot_be_written(tmp_path):
    a_file = tmp_path / "a-file"
    a_file.write_text("mine")
    for out, named in (
        (a_file, "is a file"),
        (a_file / "below", "is a file"),
        ("/proc/jaxrotor-test/out", "cannot create it: /proc does not allow a new folder"),
    ):
        proc = _cli(["simulate", "--out", str(out)])
        assert proc.returncode == 2 and named in proc.stderr and "--out" in proc.stderr
        assert "Traceback" not in proc.stderr
    assert a_file.read_text() == "mine"


def test_version_and_help_with_defaults():
    proc = _cli(["--version"])
    assert proc.returncode == 0 and proc.stdout.strip() == f"jaxrotor {__version__}"
    help_text = _cli(["simulate", "--help"]).stdout
    for default in (
        "(default: 100.0)",
        "(default: 1e-05)",
        "(default: 10000.0)",
        "(default: True)",
    ):
        assert default in help_text, default
    assert "START:STOP:COUNT" in _cli(["sweep", "--help"]).stdout


def test_every_help_says_each_default_once_and_no_literal_percent():
    for module in cli.SUBCOMMANDS:
        name = module.__name__.rpartition(".")[2]
        out = io.StringIO()
        with contextlib.redirect_stdout(out), pytest.raises(SystemExit):
            cli.parser().parse_args([name, "--help"])
        text = " ".join(out.getvalue().split())  # argparse wraps lines
        assert "(default: None)" not in text and "%%" not in text, name
        for option in text.split(" --")[1:]:
            assert option.count("(default:") <= 1, (name, option)


def test_speeds_in_rpm():
    import math

    from jaxrotor.cli._common import number_list

    args = cli.parser().parse_args(["simulate", "--speed", "12000rpm"])
    assert args.speed == pytest.approx(12000 * 2 * math.pi / 60, rel=1e-15)
    assert cli.parser().parse_args(["modes", "--speed", "100 rad/s"]).speed == 100.0
    assert number_list("600:1200:2rpm", "--speeds") == pytest.approx([20 * math.pi, 40 * math.pi])
    assert number_list("100:50:3", "--speeds") == [100.0, 75.0, 50.0]  # in the order given


def test_every_line_of_a_command_starts_with_its_name(capsys):
    assert cli.main(["simulate", "--speed", "abc"]) == 2
    assert capsys.readouterr().err.startswith("jaxrotor simulate: error:")


def test_a_record_too_large_for_memory_is_refused_before_any_step(tmp_path, capsys):
    out = tmp_path / "big"
    assert cli.main(["simulate", "--record", "1e4", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "1e+08 samples" in err and "GB of memory" in err and "--sample-rate" in err, err
    assert not out.exists()


def test_help_version_and_argument_errors_import_neither_jax_nor_numpy():
    """They answer before the 3 s import of JAX (the wall time: benchmarks/startup.py)."""
    probe = (
        "import sys, contextlib, io\n"
        "from jaxrotor.cli import main\n"
        "codes = []\n"
        "for argv in (['--version'], ['simulate', '--help'], ['simulate', '--speed', 'abc'],\n"
        "             ['diagnose', '--help'], ['sweep', '--speeds', 'x']):\n"
        "    with contextlib.redirect_stdout(io.StringIO()), "
        "contextlib.redirect_stderr(io.StringIO()):\n"
        "        codes.append(main(argv))\n"
        "print(codes, sorted(m for m in ('jax', 'numpy', 'matplotlib') if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[0, 0, 2, 0, 2] []", out.stdout + out.stderr


@pytest.mark.parametrize(
    "sig, code, word",
    [(signal.SIGINT, 130, "interrupted (Ctrl-C)"), (signal.SIGTERM, 143, "terminated (SIGTERM)")],
)
def test_simulate_interrupted_exits_with_one_line_and_leaves_nothing(tmp_path, sig, code, word):
    out = tmp_path / "new" / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "jaxrotor.cli", "simulate", "--out", str(out)],
        stderr=subprocess.PIPE,
        text=True,
        # a test process may run with SIGINT ignored (a shell's background job, a pytest-xdist
        # worker), which a child inherits: Python then never raises KeyboardInterrupt. The
        # command runs as from a terminal, with the default disposition.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert proc.stderr is not None
    line = ""
    while "transient" not in line and proc.poll() is None:
        line = proc.stderr.readline()
    time.sleep(0.5)
    proc.send_signal(sig)
    err = proc.stderr.read()
    proc.wait(timeout=60)
    assert proc.returncode == code, err
    assert "Traceback" not in err
    lines = [x for x in err.splitlines() if word in x]
    assert len(lines) == 1 and "% done" in lines[0] and "rerun the same command" in lines[0]
    assert not (tmp_path / "new").exists(), "the folders this run made are removed"


def test_the_command_keeps_numpys_blas_on_one_thread_unless_the_user_set_it(
    monkeypatch, tmp_path, capsys
):
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("MKL_NUM_THREADS", "3")  # the user's own setting wins
    assert cli.main(["modes", "--machine", str(tmp_path / "none.toml")]) == 2
    assert os.environ["OPENBLAS_NUM_THREADS"] == "1"
    assert os.environ["MKL_NUM_THREADS"] == "3"
    assert "no such file" in capsys.readouterr().err
