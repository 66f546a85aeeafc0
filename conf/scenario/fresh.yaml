# A reporting set: 256 generated scenarios of the training world, drawn with generator seed 2, so none is
# a training scenario (seed 0) or a validation one (seed 1; validation is what picks best.pt, which makes a
# best.pt's validation score optimistic). Nothing is chosen on this set: it measures a chosen policy on the
# training world without that selection's bias, with 4x the validation set's scenarios.
defaults:
  - train
num_scenarios: 256
seed: 2
include_world_scenarios: false
