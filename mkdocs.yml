# The documentation site: `python -m pip install -e ".[docs]" && mkdocs build` (into site/).
# .ci/run builds it with --strict. docs/hooks.py generates the Configuration page from the
# code of `sonarnav config show` and the Performance page from benchmarks/results.json.
site_name: sonarnav
site_description: >-
  Sonar certainty-grid mapping and Vector Field Histogram (VFF, VFH, VFH+, VFH*)
  navigation for a quadrotor: library, command line and simulator.
docs_dir: docs

theme:
  name: material
  font: false            # no web fonts: the site reads offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
    - toc.follow

# the measurement scripts and the hooks file live beside the pages but are not pages
exclude_docs: |
  /scripts/
  /hooks.py

hooks:
  - docs/hooks.py

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            show_source: false
            show_submodules: false
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts:
      - Sensing: concepts/sensing.md
      - Mapping: concepts/mapping.md
      - Planning: concepts/planning.md
      - Vehicle: concepts/vehicle.md
      - Simulator: concepts/simulator.md
      - Localization: concepts/localization.md
  - Planners:
      - VFH family: planners/vfh.md
      - BendyRuler: planners/bendy-ruler.md
      - vfh-star-global: planners/vfh-star-global.md
      - Sampling planners (OMPL): planners/sampling.md
  - Experiments:
      - Monte Carlo: montecarlo.md
      - Reproducing Table 5.1: experiments/table-5-1.md
      - BARN: experiments/barn.md
      - Generated worlds: experiments/generated-worlds.md
      - Dask: experiments/dask.md
  - Tools:
      - Recordings for Foxglove: tools/recordings.md
      - Animations: tools/animations.md
      - Gymnasium environment: tools/gymnasium.md
      - Maps and world files: tools/maps.md
      - Examples: tools/examples.md
      - Flying a real vehicle: tools/mavlink.md
  - Configuration: configuration.md
  - Reliability: reliability.md
  - Reproducibility: reproducibility.md
  - Performance: performance.md
  - Design:
      - Architecture: architecture.md
      - Additions to the thesis: additions.md
      - Mutation testing: mutation.md
      - Dependencies: dependencies.md
  - API reference:
      - reference/index.md
      - sonarnav: reference/sonarnav.md
      - sonarnav.world: reference/world.md
      - sonarnav.sensing: reference/sensing.md
      - sonarnav.mapping: reference/mapping.md
      - sonarnav.planning: reference/planning.md
      - sonarnav.vehicle: reference/vehicle.md
      - sonarnav.sim: reference/sim.md
      - sonarnav.recording: reference/recording.md
      - sonarnav.onboard: reference/onboard.md
      - sonarnav.evaluation: reference/evaluation.md
      - sonarnav.envs: reference/envs.md
