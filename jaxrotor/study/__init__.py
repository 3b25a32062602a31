"""The paper's study (Sec. 3, Figs. 5-19) reproduced figure by figure, with a report per claim.

``reproduce(out, quick=False)`` runs every case with the paper's protocol (dt = 1e-5 s, 500
transient periods; ``quick`` shortens the transient to 0.2 s from the static equilibrium and the
records, and thins the speed grid, but still makes every figure), writes the PNGs and
``report.md``. Signals: the disk's vertical displacement (``disk_y``), the paper's "rotor
response"; records of whole shaft periods with f_i within 0.05 bin of a bin.

The study is data: :data:`FIGURES` registers one function per figure with the cases it reads
(:mod:`jaxrotor.study.figures`), the plan of cases is derived from it (:func:`study_cases`), and the
paper's statements are a table (:data:`jaxrotor.paper.PAPER`). ``reproduce`` runs the plan,
then loops over the registry.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from jaxrotor.files import save_figure
from jaxrotor.paper import PAPER, PaperValue
from jaxrotor.study import causes as causes_module
from jaxrotor.study.figures import FIGURES, Claim, StudyFigure, waterfall_speeds
from jaxrotor.study.report import Sections, write_report
from jaxrotor.study.runner import CHANNEL, Case, Run, Runner, Task, parallel_map

__all__ = [
    "CHANNEL",
    "FIGURES",
    "PAPER",
    "Case",
    "Claim",
    "PaperValue",
    "Run",
    "Runner",
    "StudyFigure",
    "Task",
    "parallel_map",
    "reproduce",
    "study_cases",
    "study_tasks",
    "waterfall_speeds",
]


def _fundamental(runner: Runner, location: str) -> float:
    from jaxrotor.study.figures import amplitude

    return amplitude(runner.run(location, 100.0), "f", 100.0)


def study_cases(quick: bool) -> list[Case]:
    """Every case the registered figures read, each once, in the order of the figures."""
    return list(dict.fromkeys(c for fig in FIGURES for c in fig.cases(quick)))


def study_tasks(quick: bool, log: Callable[[str], None] = lambda s: None) -> list[Task]:
    """The registered figures' computations other than cases (Fig. 6's run-up and run-down)."""
    return [t for fig in FIGURES for t in fig.tasks(quick, log)]


def reproduce(
    out: Path | str,
    quick: bool = False,
    progress: Callable[[str], None] | None = None,
    devices=None,
    client=None,
    transient: str = "settled",
) -> Path:
    """Run the study, write the figures and ``report.md`` into ``out``; returns the report path.

    ``transient``: 'settled' (the settled transient and records that resolve the defect's lattice,
    :class:`Runner`) or 'paper' (500 periods and 1 s records). ``quick``: a structural run for the
    tests (fewer speeds, 0.25 s records); its verdicts are not the study's.

    The cases and the other runs go on threads, one per device of ``devices`` (default: all
    local devices; the ``jaxrotor reproduce`` command gives the CPU one device per core, and
    on a CPU the threads share its first device, :func:`jaxrotor.study.runner.run_lanes`),
    longest first; then the figures are drawn.
    ``progress`` (None: silent) receives one line of text per finished run and stage. With a
    Dask ``client`` (:func:`jaxrotor.runs.distributed.connect`) the cases run as tasks on its
    workers instead.
    """
    log = progress or (lambda s: None)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runner = Runner(quick, log, devices, client, transient)
    cases, tasks = study_cases(quick), [*study_tasks(quick, log), causes_module.CAMPBELL_TASK]
    probes = causes_module.sensitivity_tasks(quick)
    log(
        f"jaxrotor reproduce: {len(cases)} cases + {len(tasks)} other runs + {len(probes)} "
        f"sensitivity runs, {len(runner.lanes)} at a time"
    )
    try:
        # every run first, longest first, the sensitivity's short ones last; then the figures.
        # Drawing while runs went on was no faster on two cores (62.0 s against 62.2 s, and 8 s
        # more CPU, measured; drawing while the cases ran: 90 and 81 s against 74 s): the
        # figures, the lattice fits and the tracing all need the GIL
        runner.prefetch(cases, [*tasks, *probes])
        log(f"[{runner.elapsed:7.1f} s] every run done; drawing the figures")
        claims: list[Claim] = []
        for fig in FIGURES:
            figure, rows = fig.draw(runner)
            if figure is not None:  # laid out by tight_layout, inside their canvas: no crop
                save_figure(figure, out / f"{fig.name}.png", dpi=fig.dpi, crop=False)
            claims += rows
        paper_seconds = runner.elapsed
        log(f"[{runner.elapsed:7.1f} s] the paper's cases and figures done; computed sections ...")
        start = time.perf_counter()
        causes = {i: causes_module.cause(c) for i, c in enumerate(claims, 1) if not c.holds}
        figure, _ = causes_module.campbell_figure(runner.task(causes_module.CAMPBELL_TASK.name))
        save_figure(figure, out / "campbell.png", dpi=90, crop=False)
        fundamentals = {loc: _fundamental(runner, loc) for loc in ("none", "A", "B")}
        jobs = causes_module.sensitivity_jobs(quick)
        table, _ = causes_module.sensitivity_table(jobs, [runner.task(t.name) for t in probes])
        sections = Sections(
            causes_module.modal_table_markdown(),
            causes_module.mirror_markdown(fundamentals),
            table,
            time.perf_counter() - start,
        )
    except BaseException:
        runner.close(cancel=True)
        raise
    runner.close()
    report = write_report(out, claims, quick, runner, sections, causes)
    log(
        f"[{runner.elapsed:7.1f} s] paper's cases and figures {paper_seconds:.0f} s, computed "
        f"sections after them {sections.seconds:.0f} s"
    )
    log(f"[{runner.elapsed:7.1f} s] wrote {report}")
    return report
