# Held-out deterministic evaluation during training: the validation set (evaluation.scenario, from
# conf/scenario/validation.yaml), or the listed named episodes when `episodes` is not empty; `runs` seeded
# runs each.
episodes: []
runs: 1
every_frames: 20000
baseline: true
at_start: true  # also evaluate the untrained policy (frame 0 of the learning curve)
