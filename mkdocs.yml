# The docs site: `mkdocs build --strict` (tests/test_docs.py does, in CI); the output, site/, is not tracked.
site_name: tmc_mujoco
docs_dir: docs
site_dir: site
strict: true
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Python API: python-api.md
  - The controller library: controller.md
  - The method: method.md
  - Scenarios and models: scenarios.md
  - Runs and recordings: recordings.md
  - Straight lines and waypoints: paths.md
  - Third-order moves: third-order.md
  - Robustness: robustness.md
  - Benchmarks: benchmarks.md
  - API reference: api.md
  - Known limits: limits.md
  - Development: development.md
  - Mutation testing: mutation.md
validation:
  links:
    anchors: warn
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: google
            show_source: false
            heading_level: 3
            members_order: source
