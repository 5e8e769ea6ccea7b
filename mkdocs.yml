site_name: humanbody
site_description: Human gait dynamics on Pinocchio
repo_url: ""
docs_dir: docs
nav:
  - Getting started: index.md
  - Your own trial: trial.md
  - Many trials: batch.md
  - Conventions: conventions.md
  - Body model: body-model.md
  - Contact and inverse dynamics: inverse.md
  - Forward dynamics: forward.md
  - Replay: replay.md
  - Performance: performance.md
  - Validation: validation.md
  - Comparison with other tools: comparison.md
  - Architecture: architecture.md
  - API reference: api.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: google
            show_source: false
            members_order: source
            show_root_heading: true
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
