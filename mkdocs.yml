site_name: sphjet
site_description: Weakly compressible SPH for free-surface liquid flow and impinging liquid jets
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

nav:
  - Home: index.md
  - Install: install.md
  - First run: first-run.md
  - Command line: cli.md
  - Python:
      - Tutorial: python-api.md
      - Reference: python-reference.md
  - Scenes: scenes.md
  - Scene file: scene-file.md
  - Setup from arrays and meshes: setup.md
  - Gauges: gauges.md
  - Impinging jets: jets-scene.md
  - The liquid's surface: surface.md
  - Validation: validation.md
  - Sweeps: sweeps.md
  - The model: model.md
  - Reliability: reliability.md
  - Reports:
      - reports.md
      - Validation: reports/validation.md
      - Jets: reports/jets.md
      - Spray: reports/spray.md
      - Performance: reports/performance.md
  - Changelog: changelog.md

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [python]
          options:
            show_source: false
            show_root_heading: true
            inherited_members: true
            members_order: source
            docstring_style: sphinx
            show_if_no_docstring: true
            show_signature_annotations: true
            separate_signature: true

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  links:
    not_found: warn
    anchors: warn
