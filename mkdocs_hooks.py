"""mkdocs hooks of the documentation site (mkdocs.yml; mkdocs build --strict).

- ``<!-- jaxrotor-help: NAME -->`` in a page becomes ``jaxrotor NAME --help``, from the command's
  own parser (so a page per command cannot drift from the flags);
- the notebooks come from ``notebooks/``; where the test suite has executed one
  (``tests/test_notebooks.py`` keeps the executed copy in ``build/notebooks/``), that copy, with
  its outputs, is rendered instead.
"""

from __future__ import annotations

import re
from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parent
HELP = re.compile(r"<!-- jaxrotor-help: ([a-z]+) -->")


def _help(name: str) -> str:
    import io
    from contextlib import redirect_stdout

    from jaxrotor.cli import parser

    out = io.StringIO()
    with redirect_stdout(out):
        try:
            parser().parse_args([name, "--help"])
        except SystemExit:
            pass
    return "```text\n" + out.getvalue().rstrip() + "\n```"


def on_page_markdown(markdown, page, config, files):
    return HELP.sub(lambda m: _help(m.group(1)), markdown)


def on_files(files, config):
    from mkdocs_jupyter.plugin import NotebookFile  # a page to mkdocs-jupyter, not a static file

    executed = ROOT / "build" / "notebooks"
    for source in sorted((ROOT / "notebooks").glob("*.ipynb")):
        folder = executed if (executed / source.name).is_file() else source.parent
        file = File(
            f"notebooks/{source.name}",
            src_dir=str(folder.parent),
            dest_dir=config["site_dir"],
            use_directory_urls=config["use_directory_urls"],
        )
        files.append(NotebookFile(file, **config))
    return files
