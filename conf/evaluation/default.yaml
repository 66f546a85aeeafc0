# Held-out deterministic evaluation during training: the listed episodes (empty: every scenario of the
# training world), `runs` seeded runs each.
episodes: []
runs: 2
every_frames: 20000
baseline: true
