# Root config of `python -m sfw_rl.train`. Every group is typed by sfw_rl/config.py:TrainConfig
# (train_schema): an unknown key or a wrong type fails before anything runs.
defaults:
  - train_schema
  - scenario: train
  - sim: default
  - planner: sfw
  - env: default
  - reward: paper
  - weights: paper
  - agent: sac
  - collector: multi_sync
  - logger: csv
  - evaluation: default
  - scenario@evaluation.scenario: validation
  - record: default
  - _self_

name: train
seed: 0
device: cpu  # cpu | cuda: one value moves simulator, planner and networks
planner:
  device: ${device}

hydra:
  callbacks:
    keep_old_run_folder:  # a refused hydra.run.dir=<old run> leaves the old run's .hydra/ as it was
      _target_: sfw_rl.runs.hydra_callbacks.KeepOldRunFolder
  run:
    dir: outputs/${name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/multirun/${name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}
  job:
    chdir: false
    config:
      override_dirname:
        exclude_keys: [experiment, hydra.launcher, hydra/launcher]
