# The docs site: `uv run mkdocs build --strict` (run by .ci/run; a broken link, a missing anchor or
# a bad docstring cross-reference fails it); `uv run mkdocs serve` to read it locally.
site_name: heavylift
site_description: Whole-body control of an upper-body dual-arm robot picking up heavy objects of unknown mass (MuJoCo simulation).
repo_name: heavylift
docs_dir: docs
site_dir: site
strict: true

# the page generator runs at build time; it is not a page itself
exclude_docs: |
  gen_ref_pages.py
  hooks.py

# Sphinx roles of the docstrings (:func:`x`) rendered as plain code
hooks:
  - docs/hooks.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
  palette:
    - scheme: default

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

plugins:
  - search
  # one API page per module of src/heavylift, walked at build time (docs/gen_ref_pages.py), so a
  # module moved or added needs no edit here
  - gen-files:
      scripts:
        - docs/gen_ref_pages.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_submodules: false
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
            heading_level: 1

nav:
  - Home: index.md
  - Commands: commands.md
  - The pick-up against Fig. 7: pickup.md
  - Planners: planners.md
  - Circle tracking: circle.md
  - The robot experiment: experiment.md
  - Seeing a run: seeing-a-run.md
  - Safety and faults: safety.md
  - Bad input and faults: bad-input.md
  - Sweeps, load charts and tuning: sweeps.md
  - Where the load's weight sits: load.md
  - The QP controller: qp.md
  - Results at a glance: results.md
  - Performance: performance.md
  - The robot: robot.md
  - Robot mapping files: robot-mapping.md
  - Planners and load charts on G1 and TALOS: robots-compared.md
  - Holding a heavy box: grasp.md
  - Active legs: legs.md
  - Using it as a library: library.md
  - Design choices: design.md
  - Architecture: architecture.md
  - Extending it: extending.md
  - Development: development.md
  - API reference: reference/
