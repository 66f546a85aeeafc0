# Root config of `python -m sfw_rl.evaluate`, typed by sfw_rl/config.py:EvaluateConfig.
#   python -m sfw_rl.evaluate planner=sfw scenario=crossing
#   python -m sfw_rl.evaluate suite=paper methods=[dwa,sfw,sfw_sac] checkpoint=<run folder> runs=10
defaults:
  - evaluate_schema
  - sim: default
  - planner: sfw
  - env: default
  - reward: paper
  - weights: paper
  - scenario: default
  - suite: none
  - record: default
  - _self_

name: evaluate
seed: 0
device: cpu
methods: [planner]
checkpoint: null
runs: 1
plots: true
planner:
  device: ${device}

hydra:
  callbacks:
    keep_old_report_folder:  # a refused hydra.run.dir=<old folder> leaves that folder's .hydra/ as it was
      _target_: sfw_rl.runs.hydra_callbacks.KeepOldReportFolder
  run:
    dir: outputs/${name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/multirun/${name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
