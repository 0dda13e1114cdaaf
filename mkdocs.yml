# The docs site: `make docs` builds it strictly into site/ (a broken link, a missing page or
# an unresolved API reference fails the build); `mkdocs serve` previews it.
site_name: TeleCoop
site_description: Gymnasium suite for dual-arm tele-cooperation with Fractal Impedance Control on two Franka Pandas in MuJoCo
docs_dir: docs
site_dir: site
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/repository_files.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting_started.md
  - Environments: environments.md
  - Controllers: controllers.md
  - The FIC law: fic.md
  - Teleoperation: teleoperation.md
  - Modelling: modelling.md
  - Parameters: parameters.md
  - Results: results.md
  - Learned operators: learned_operators.md
  - Architecture: architecture.md
  - The tick loop: tick_loop.md
  - The benchmark report: repository/results/report.md
  - Changelog: repository/CHANGELOG.md
  - API reference:
      - Environments: api/environments.md
      - Controllers: api/controllers.md
      - Teleoperation: api/teleoperation.md
      - Operators: api/operators.md
      - Run tools: api/run_tools.md
markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - tables
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false  # "a, b: text" documents two arguments at once
              warn_missing_types: false  # the types are in the signatures
            show_source: false
            show_root_heading: true
            members_order: source
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  links:
    not_found: warn
    anchors: warn
