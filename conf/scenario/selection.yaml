# A second validation set: 256 generated scenarios of the training world, drawn with generator seed 3, so
# none is a training (seed 0), validation (seed 1) or fresh (seed 2) scenario. It chooses between finished
# trainings (which seed's best.pt to ship): validation cannot, since each run's best.pt was already picked
# on it, which makes every seed's validation score optimistic by a different amount.
defaults:
  - train
num_scenarios: 256
seed: 3
include_world_scenarios: false
