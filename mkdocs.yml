site_name: dmpplus
site_description: DMP+ (Dynamic Movement Primitives with truncated kernels and local biases) and a simulated KUKA LBR iiwa 14 that draws with a pen
docs_dir: docs
site_dir: out/site  # git-ignored, as every generated output
strict: true
use_directory_urls: false

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - content.code.copy
    - toc.follow
  palette:
    primary: indigo

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts:
      - The DMP: concepts/dmp.md
      - DMP+: concepts/dmpplus.md
      - Algorithm 1, the update: concepts/algorithm1.md
      - Techniques DMP+ complements: concepts/techniques.md
      - Rhythmic DMP+: concepts/rhythmic.md
  - Examples: examples.md
  - Migrating from movement_primitives and pydmps: migrating.md
  - The simulated robot: robot.md
  - Experiments:
      - experiments/index.md
      - Table I, minimum jerk: experiments/min_jerk.md
      - Table II, UJI characters: experiments/uji.md
      - Algorithm 1 study: experiments/update_study.md
      - The figure eight on the iiwa: experiments/figure_eight.md
      - Realism, each effect alone: experiments/realism.md
      - Robustness, Monte Carlo: experiments/robustness.md
      - Against the peers: experiments/bench.md
      - Goal scaling: experiments/scaling.md
      - Obstacles on the iiwa: experiments/coupling.md
      - Black-box search: experiments/blackbox.md
      - Rhythmic on the iiwa: experiments/rhythmic.md
  - Design choices: design.md
  - Output policy: output-policy.md
  - Reliability: reliability.md
  - API reference:
      - reference/index.md
      - dmpplus:
          - dmpplus: reference/dmpplus/index.md
          - alignment: reference/dmpplus/alignment.md
          - budget: reference/dmpplus/budget.md
          - cartesian: reference/dmpplus/cartesian.md
          - cartesian_stepper: reference/dmpplus/cartesian_stepper.md
          - cartesian_state: reference/dmpplus/cartesian_state.md
          - cartesian_tail: reference/dmpplus/cartesian_tail.md
          - cartesian_ude: reference/dmpplus/cartesian_ude.md
          - coupling: reference/dmpplus/coupling.md
          - discrete: reference/dmpplus/discrete.md
          - dynamics: reference/dmpplus/dynamics.md
          - end_correction: reference/dmpplus/end_correction.md
          - errors: reference/dmpplus/errors.md
          - forcing: reference/dmpplus/forcing.md
          - generalization: reference/dmpplus/generalization.md
          - io: reference/dmpplus/io.md
          - kernels: reference/dmpplus/kernels.md
          - metrics: reference/dmpplus/metrics.md
          - model: reference/dmpplus/model.md
          - online: reference/dmpplus/online.md
          - orientation: reference/dmpplus/orientation.md
          - parameters: reference/dmpplus/parameters.md
          - period: reference/dmpplus/period.md
          - phase: reference/dmpplus/phase.md
          - playback: reference/dmpplus/playback.md
          - quaternion: reference/dmpplus/quaternion.md
          - regression: reference/dmpplus/regression.md
          - relearn: reference/dmpplus/relearn.md
          - rhythmic: reference/dmpplus/rhythmic.md
          - rhythmic_playback: reference/dmpplus/rhythmic_playback.md
          - rhythmic_update: reference/dmpplus/rhythmic_update.md
          - rollout: reference/dmpplus/rollout.md
          - schema: reference/dmpplus/schema.md
          - selection: reference/dmpplus/selection.md
          - splice: reference/dmpplus/splice.md
          - stability: reference/dmpplus/stability.md
          - state: reference/dmpplus/state.md
          - stepper: reference/dmpplus/stepper.md
          - trajectories: reference/dmpplus/trajectories.md
          - update: reference/dmpplus/update.md
          - viapoint: reference/dmpplus/viapoint.md
      - dmpplus.datasets:
          - dmpplus.datasets: reference/dmpplus/datasets/index.md
          - uji: reference/dmpplus/datasets/uji.md
          - uji_sample: reference/dmpplus/datasets/uji_sample.md
          - uji_text: reference/dmpplus/datasets/uji_text.md
      - sim:
          - sim: reference/sim/index.md
          - bench: reference/sim/bench.md
          - compiled_law: reference/sim/compiled_law.md
          - control: reference/sim/control.md
          - controller_model: reference/sim/controller_model.md
          - draw: reference/sim/draw.md
          - drawing: reference/sim/drawing.md
          - errors: reference/sim/errors.md
          - ik: reference/sim/ik.md
          - kinematics: reference/sim/kinematics.md
          - metrics: reference/sim/metrics.md
          - path_file: reference/sim/path_file.md
          - paths: reference/sim/paths.md
          - plant: reference/sim/plant.md
          - plant_writer: reference/sim/plant_writer.md
          - render: reference/sim/render.md
          - rig: reference/sim/rig.md
          - robot: reference/sim/robot.md
          - scene: reference/sim/scene.md
          - steplog: reference/sim/steplog.md
          - teach: reference/sim/teach.md
          - teaching: reference/sim/teaching.md
          - torque_loop: reference/sim/torque_loop.md
          - tracking: reference/sim/tracking.md
          - trajectory: reference/sim/trajectory.md
          - viewer: reference/sim/viewer.md
      - runio:
          - runio: reference/runio/index.md
          - args: reference/runio/args.md
          - checks: reference/runio/checks.md
          - cli: reference/runio/cli.md
          - errors: reference/runio/errors.md
          - folder: reference/runio/folder.md
          - journal: reference/runio/journal.md
          - lock: reference/runio/lock.md
          - write: reference/runio/write.md
  - Changelog: changelog.md

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - footnotes
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      check_paths: true

extra_javascript:
  - vendor/katex/katex.min.js
  - vendor/katex/contrib/auto-render.min.js
  - javascripts/katex.js
extra_css:
  - vendor/katex/katex.min.css

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            preload_modules: [dataclasses]  # dmpplus.state re-exports dataclasses.replace
            docstring_section_style: table
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            show_if_no_docstring: true
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            inherited_members: true
            members_order: source
            filters: ["!^_"]
            heading_level: 1
