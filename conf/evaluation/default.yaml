# Held-out deterministic evaluation during training.
world: default
scenarios: []
runs: 2
every_frames: 20000
baseline: true
