# The validation set: 64 fixed scenarios of the training world from the training generator, drawn with
# another seed (scenario i depends only on (seed, i), so no validation scenario is a training one), without
# the world's hand-made scenarios, and away from the held-out test episodes like every generated scenario.
# Training evaluates on it (learning curves, best.pt); tune here, never on the test episodes.
defaults:
  - train
num_scenarios: 64
seed: 1
include_world_scenarios: false
