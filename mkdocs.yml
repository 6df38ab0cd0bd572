# oval's docs site: `pip install -e ".[docs]"`, then `mkdocs build --strict`
# (or `mkdocs serve` to read it at http://127.0.0.1:8000 while editing).
# MkDocs reads docs/ as it is (the same Markdown GitHub shows); --strict makes
# every warning an error: a broken link or anchor, a page missing from docs/,
# an API name mkdocstrings cannot find (tests/test_docs_site.py checks it).
site_name: oval
site_description: DEM element tests of dense granular assemblies (OVAL re-created)
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  *.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
validation:
  omitted_files: info  # a new page not yet in the nav is still built
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  not_found: warn
hooks:
  - docs/site_hooks.py
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - pymdownx.superfences
  - toc:
      permalink: true
      # GitHub's anchors (docs/ is read there too): "E- and C-files" → e--and-c-files
      slugify: !!python/object/apply:pymdownx.slugs.slugify {kwds: {case: lower}}
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
            filters: ["!^_"]
nav:
  - Home: index.md
  - Using oval:
      - User guide: user-guide.md
      - Python API: api.md
      - Coming from OVAL: migration.md
      - Samples: samples.md
      - Making assemblies: pack.md
      - Shapes: shapes.md
      - Accuracy: accuracy.md
  - Output and plots:
      - Output files: output.md
      - Micro-data: micro.md
      - Plots: plots.md
      - Plot gallery: gallery.md
      - HDF5 archive: hdf5-schema.md
  - Reference:
      - File formats: formats.md
  - Extending oval:
      - Plugin guide: plugin-guide.md
      - Architecture tour: architecture.md
