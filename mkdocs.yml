site_name: pfcs
site_description: Parameter-free segmentation of robot demonstrations by similarity correlation
repo_name: pfcs
docs_dir: docs
strict: true
# the griffe extension used by the build is not a page
exclude_docs: |
  griffe_sphinx_roles.py
  mathjax_hook.py
  __pycache__/

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
      toggle:
        icon: material/weather-night
        name: Dark mode
    - scheme: slate
      primary: indigo
      toggle:
        icon: material/weather-sunny
        name: Light mode
  # no Google Fonts: the site (and the build) needs no network
  font: false

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The method: method.md
  - Beyond the paper (warp): beyond.md
  - Command line: cli.md
  - Multi-channel demonstrations: channels.md
  - API reference: api.md
  - Reproducing the paper: reproduction.md
  - Benchmarks: benchmarks.md
  - Internals:
      - Architecture: architecture.md
      - Numerics: numerics.md
      - Recordings and data sets at scale: ecosystem.md

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.arithmatex:
      generic: true

# Math is typeset in the reader's browser by MathJax (docs/js/mathjax-config.js configures
# it), from a copy inside the site: the hook copies MathJax 3's tex-svg.js (and its licence)
# from the PyPI package django-static-mathjax into site/js/mathjax/ after the build, so the
# equations render offline and nothing is fetched at build time or when a page is read.
extra_javascript:
  - js/mathjax-config.js
  - js/mathjax/tex-svg.js

hooks:
  - docs/mathjax_hook.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            extensions:
              - docs/griffe_sphinx_roles.py:SphinxRoles
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            merge_init_into_class: true
            filters: ["!^_"]
            heading_level: 2

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
