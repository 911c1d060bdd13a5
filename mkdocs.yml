site_name: tturt
site_description: >-
  Switching PD / PD-SMC hovering controller for the tilting-thruster underwater robot
  TTURT: C++ core, LCM daemons, Python simulation harness
docs_dir: docs
# docs/measured/: the tables the tools write (tools/measured.py), included by the pages
exclude_docs: |
  measured/
# mkdocs build writes site/ (git-ignored); .ci/run builds with: mkdocs build --strict

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          # griffe reads python/tturt/*.py and the stubs _core.pyi, _node.pyi (no build needed)
          paths: [python]
          options:
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            members_order: source
            heading_level: 2
            filters: ["!^_"]

markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      # docs/changelog.md includes the repository's CHANGELOG.md
      base_path: ["."]
      check_paths: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guides:
      - The command line: cli.md
      - Parameter files: parameter-files.md
      - Python API: python-api.md
  - Results:
      - Against the paper: results-paper.md
      - Beyond the paper: beyond-the-paper.md
      - Real water: real-water.md
      - Studies at scale: studies.md
  - The vehicle:
      - The vehicle daemon: daemon.md
      - Software in the loop: sil.md
      - Daemon timing: timing.md
      - Building for a vehicle: vehicle-build.md
      - Signed messages: signing.md
      - Logs, replay and metrics: logs.md
      - The 3D view: viewer.md
  - Reference:
      - The model: model.md
      - The model's assumptions: assumptions.md
      - Parameter files, every key: parameters.md
      - API: api.md
      - Speed: speed.md
      - How it is checked: testing.md
  - Development:
      - Layout: layout.md
      - Adding a law, policy, vehicle or output: extending.md
      - Changelog: changelog.md
