# The documentation site: `pip install ".[docs]" && mkdocs build --strict` (or `mkdocs serve`).
# Every page is a plain Markdown file in docs/; its ```python blocks run in tests/test_docs.py.
site_name: planecam
site_description: Camera pose, focal length and aspect ratio from images of points, lines and circles on a plane
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest

# Every warning fails `mkdocs build --strict`: links to missing pages or anchors included.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - pymdownx.superfences

# The benchmark tables are included from benchmarks/*.md (the files the scripts write), so the
# site shows the last measured numbers: `--8<-- "benchmarks/NAME.md"` on a line of its own.
hooks:
  - scripts/mkdocs_hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          # Static analysis only: the compiled planecam._planecam is read from its stub
          # python/planecam/_planecam.pyi (signatures with defaults, docstrings).
          load_external_modules: false
          options:
            extensions: [scripts/griffe_sphinx_roles.py]
            allow_inspection: false
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: false
            members_order: source
            show_if_no_docstring: false
            filters: ["!^_"]
            heading_level: 2

# Adding a page: put docs/<topic>.md in the section below whose comment names its kind
# ("one line per page"). The lines marked "(reserved)" are where the pages of the parallel
# helpers go once they are merged.
nav:
  - Home: index.md
  - How-to:
      - One photo of a known rectangle: one-photo.md
      - Calibrate from a folder of photos: calibrate.md
      - Broadcast frames and lines, circles: broadcast.md
      - Sports fields and SoccerNet files: pitch.md
      - Outliers: outliers.md
      - Many problems at once: batches.md
      - Many frames at once (estimate_batch): batch.md
      - A season on Dask: dask.md
      - Click on a photo (the page): page.md
      - The page's pitch mode: ui-pitch.md
      - The command line: cli.md
      - Sequences and shots from one camera: sequences.md
      # How-to pages: one line per page.
  - Concepts:
      - Camera model and conventions: conventions.md
      - What is estimated, under which prior: estimation.md
      - The uncertainty and how it is checked: uncertainty.md
      - The paper's method and its degenerate case: method.md
      # Concept pages: one line per page.
  - Measurements:
      - Overview and how to rerun: measurements.md
      - Speed: speed.md
      - The paper's experiment: experiment.md
      # Measurement pages: one line per page.
  - Reliability: reliability.md
  - Reference:
      - planecam: api.md
      - Submodules: api-modules.md
      - Errors: errors.md
      # Reference pages (API of a new module): one line per page, or a ::: entry in api-modules.md.
