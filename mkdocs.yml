# The docs site: `make docs` builds it into site/ (strict: any warning or broken reference
# fails), opened from the file system, no server (docs/site.md says why MkDocs).
site_name: ocgp
site_description: Object-centric Gaussian processes for interactive online learning
repo_name: ocgp
docs_dir: docs
site_dir: site
use_directory_urls: false   # pages are page.html: the folder opens from disk
strict: true
exclude_docs: |
  _ext/

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    scheme: default
    primary: indigo

extra_css:
  - stylesheets/extra.css

plugins:
  - offline        # search and links that work from file://
  - search
  - markdown-exec  # the tutorials' code runs as the page builds
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            docstring_options:
              ignore_init_summary: false
            extensions:
              - docs/_ext/sphinx_roles.py:SphinxRoles
            members_order: alphabetical
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            merge_init_into_class: true
            show_if_no_docstring: false
            filters: ["!^_"]
            heading_level: 2
            summary:             # the exports at the top of each page; the package's
              attributes: true   # modules are not the API (only what __all__ names)
              classes: true
              functions: true
              modules: false

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - Getting started: quickstart.md
  - Results: results.md
  - Tutorials:
      - Your own robot's log: tutorials/own_robot_log.md
      - Why the frame matters: tutorials/frames.md
      - The safe planner on your own scene: tutorials/own_scene.md
      - The gymnasium environment: tutorials/gym_policy.md
      - Long interaction, bounded GP: tutorials/long_interaction.md
      - Perception noise: tutorials/perception_noise.md
  - Guides:
      - Installing: install.md
      - Your own robot's data: robot_logs.md
      - The MuJoCo tabletop: sim.md
      - Your own scene: scenes.md
      - Objects and outcomes: outcomes.md
      - Worlds: world.md
      - Meta-World and FetchPush: external.md
      - Planning: planning.md
      - Pushing to a pose: push.md
      - Kernels and scikit-learn: kernels.md
      - Fitting hyperparameters: gp_fitting.md
      - The bounded-cost GP: bounded_gp.md
      - Perception in the loop: perception.md
      - Honest uncertainty: uncertainty.md
      - Learning across objects: priors.md
      - Run directories and recordings: runs.md
      - Benchmarks: benchmarks.md
      - Design: architecture.md
  - API reference:
      - api/index.md
      - ocgp: api/ocgp.md
      - ocgp.geometry: api/geometry.md
      - ocgp.gp: api/gp.md
      - ocgp.models: api/models.md
      - ocgp.planning: api/planning.md
      - ocgp.world: api/world.md
      - ocgp.sim: api/sim.md
      - ocgp.sklearn: api/sklearn.md
      - ocgp.robotlog: api/robotlog.md
      - Episodes and scenes: api/experiments.md
  - About these docs: site.md
