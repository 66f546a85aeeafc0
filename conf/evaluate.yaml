# Root config of `python -m sfw_rl.evaluate`, typed by sfw_rl/evaluate.py:EvaluateConfig.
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
# best fixed weights [d, h, v, o, s] of a planner.weights sweep on the training world's hand-made scenarios
# (scenario=train_named, 2 runs; README "Results" has the command); never tuned on the test episodes
static_best: [1.5, 0.3, 1.0, 1.0, 1.0]
planner:
  device: ${device}

hydra:
  run:
    dir: outputs/${name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/multirun/${name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
