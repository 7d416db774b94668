# The documentation site: sources under docs/, built by `mkdocs build --strict` (the [docs] extra).
site_name: quadtrack
site_description: A simulated quadrotor tracks a moving ground car. A benchmark with MuJoCo, filterpy, OSQP and Rerun.
repo_name: quadtrack
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  /*.py
  /site_check.js
  /figures.json
  /data/
theme:
  name: material
  font: false  # no web fonts: the site works offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      toggle:
        icon: material/weather-night
        name: Dark mode
    - scheme: slate
      toggle:
        icon: material/weather-sunny
        name: Light mode
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - attr_list
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_toc_entry: true
            members_order: source
            heading_level: 2
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
validation:
  nav:
    omitted_files: info
    not_found: warn
  links:
    not_found: warn
    anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Using quadtrack:
      - Command line: cli.md
      - Scenario files: scenarios.md
      - Recordings: recordings.md
      - Benchmarks: benchmark.md
      - Leaderboard: leaderboard.md
      - Sweeps and Ray clusters: sweeps.md
      - Gymnasium environments: gym.md
  - Writing plugins: plugins.md
  - The simulation:
      - A realistic world: realistic.md
      - The estimator: estimator.md
      - The nonlinear MPC: nmpc.md
      - Landing and grasping: landing-grasping.md
      - The rendered camera: vision.md
      - Speed: speed.md
  - Reference:
      - Scenario keys: reference/scenario-keys.md
      - Metrics JSON: reference/metrics.md
      - "API: quadtrack.contracts": api/contracts.md
      - "API: quadtrack.plugins": api/plugins.md
      - "API: Gymnasium envs": api/envs.md
  - Architecture: architecture.md
  - Contributing: contributing.md
