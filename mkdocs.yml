site_name: jaxrotor
site_description: Differentiable rotor / ball-bearing / squeeze-film-damper simulation in JAX
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
nav:
  - Home: index.md
  - A tour of the API: tour.md
  - Commands:
      - Overview: cli.md
      - simulate: commands/simulate.md
      - sweep: commands/sweep.md
      - reproduce: commands/reproduce.md
      - design: commands/design.md
      - modes: commands/modes.md
      - campbell: commands/campbell.md
      - machine: commands/machine.md
      - runup: commands/runup.md
      - jump: commands/jump.md
      - identify: commands/identify.md
      - uncertainty: commands/uncertainty.md
      - diagnose: commands/diagnose.md
  - The model:
      - How the paper is read: model.md
      - Assumptions and deviations: assumptions.md
      - Your machine: machine.md
      - Diagnosing a measurement: diagnosis.md
      - Clusters: distributed.md
  - Notebooks:
      - Quickstart: notebooks/01_quickstart.ipynb
      - Waterfalls: notebooks/02_waterfalls.ipynb
      - Damper placement: notebooks/03_damper_placement.ipynb
      - Damper design: notebooks/04_damper_design.ipynb
      - Explorer: notebooks/05_explorer.ipynb
      - Defects and identification: notebooks/06_defects_and_identification.ipynb
      - Your machine: notebooks/07_your_machine.ipynb
      - Diagnose a measurement: notebooks/08_diagnose_a_measurement.ipynb
  - API reference: api.md
  - Benchmarks: benchmarks.md
  - Changelog: changelog.md
hooks:
  - mkdocs_hooks.py
plugins:
  - search
  - mkdocs-jupyter:
      execute: false
      include: ["*.ipynb"]
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
markdown_extensions:
  - tables
  - admonition
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
