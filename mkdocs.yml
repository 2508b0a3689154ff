# The user's guide: `mkdocs build` (offline; tests/test_guide.py builds it
# with --strict), `mkdocs serve` to read it at http://127.0.0.1:8000.
site_name: harness
site_description: A JSBSim-backed validation harness for vision-based landing of a quadcopter
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  font: false            # no web fonts: the site builds and reads offline
  features:
    - content.code.copy
plugins:
  - search
  - offline
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Getting started: index.md
  - Your own stack: your-stack.md
  - External stacks over MAVLink: external.md
  - Your own site and checkpoint: your-site.md
  - Campaigns and parameters: campaigns.md
  - Moving platforms: moving.md
  - Obstacles: obstacles.md
  - Perception error models: pem.md
  - What the stack knows, what the camera sees: camera.md
  - Reading a report: report.md
  - The CI gate: ci-gate.md
  - Compare and search: compare-search.md
  - Campaigns on Dask: dask.md
  - The built-in stack's constants: constants.md
  - What it measures here: measurements.md
  - Frames, units and determinism: conventions.md
  - Architecture: architecture.md
  - Reference:
      - Campaign parameters: reference/parameters.md
      - Commands: reference/cli.md
      - Row and telemetry columns: reference/columns.md
      - Shipped sites and campaigns: reference/data.md
