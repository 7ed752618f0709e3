# The documentation site: `make docs` builds it strictly into site/ (git-ignored); CI runs it.
# Everything is local at build time: no social cards, no web fonts, no remote inventories.
# Generated at build time (docsgen/gen_files.py): envs/<id>.md, one page per registered env id
# from its class docstring and a constructed env, and reference/*.md, the API reference.
site_name: ucpr_gym
site_description: >-
  A Gymnasium/PyBullet reinforcement-learning benchmark for an under-constrained
  cable-suspended parallel robot with movable cable masts
repo_name: ucpr_gym
docs_dir: docs
site_dir: site
strict: true
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

theme:
  name: material
  font: false
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      toggle:
        icon: material/weather-night
        name: Dark mode
    - scheme: slate
      toggle:
        icon: material/weather-sunny
        name: Light mode

plugins:
  - search
  - gen-files:
      scripts:
        - docsgen/gen_files.py
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            extensions:
              - griffe_sphinx  # `#:` comments above module constants are their docstrings
              - docsgen/griffe_roles.py:SphinxRoles
            show_source: false
            show_if_no_docstring: true
            show_root_heading: true
            show_root_full_path: true
            show_submodules: false
            members_order: source
            heading_level: 2
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true

markdown_extensions:
  - admonition
  - attr_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

nav:
  - Home: index.md
  - Environments:
      - Overview: environments.md
      - UCPR-v0: envs/UCPR-v0.md
      - UCPR-Masts-v0: envs/UCPR-Masts-v0.md
      - UCPR-Masts-v1: envs/UCPR-Masts-v1.md
  - Guides:
      - Training, evaluation, pretrained agents and the batched backend: training.md
      - Tuning and scaling out on PostgreSQL: tuning.md
      - ucpr plan for robot builders: plan.md
      - The simulator: simulator.md
      - The model: model.md
      - Physics: physics.md
      - Testing and benchmarks: testing.md
      - What loading a file can do (security): security.md
  - Results:
      - Leaderboard: results/leaderboard.md
      - Standard learners: results/learners.md
      - Sweeps of the learners: results/sweeps.md
      - Reliability (hostile-input cases): results/reliability.md
      - Experiment history: results/history.md
      - Scripted baselines: results/baselines.md
  - Design:
      - Architecture and conventions: design.md
      - Repository layout: layout.md
  - API reference:
      - ucpr_gym and its root modules: reference/index.md
      - ucpr_gym.laws: reference/laws.md
      - ucpr_gym.model: reference/model.md
      - Planning:
          - ucpr_gym.planning: reference/planning.md
          - ucpr_gym.planning.paths: reference/planning/paths.md
          - ucpr_gym.planning.profiles: reference/planning/profiles.md
          - ucpr_gym.planning.timing: reference/planning/timing.md
      - ucpr_gym.control: reference/control.md
      - ucpr_gym.sim: reference/sim.md
      - ucpr_gym.batched: reference/batched.md
      - ucpr_gym.masts: reference/masts.md
      - Environments:
          - ucpr_gym.envs: reference/envs.md
          - ucpr_gym.envs.masts: reference/envs/masts.md
          - ucpr_gym.envs.tracking: reference/envs/tracking.md
      - ucpr_gym.baselines: reference/baselines.md
      - Integrations:
          - ucpr_gym.integrations: reference/integrations.md
          - ucpr_gym.integrations.sb3: reference/integrations/sb3.md
      - ucpr_gym.evaluation: reference/evaluation.md
      - ucpr_gym.figures: reference/figures.md
      - Training:
          - ucpr_gym.training: reference/training.md
          - ucpr_gym.training.evaluate: reference/training/evaluate.md
          - ucpr_gym.training.imitation: reference/training/imitation.md
          - ucpr_gym.training.oracle: reference/training/oracle.md
          - ucpr_gym.training.options: reference/training/options.md
          - ucpr_gym.training.sb3: reference/training/sb3.md
          - ucpr_gym.training.sbx: reference/training/sbx.md
          - ucpr_gym.training.tune: reference/training/tune.md
      - ucpr_gym.cli: reference/cli.md
