# Generated scenarios in a layout of your own, for reporting (nothing held out, since a new layout has no
# test episodes; no hand-made scenarios): 128 drawn with generator seed 1, so the README's layout results
# (rooms, hall, lcorridor) are exactly this set. The world is required, by name or path:
#   python -m sfw_rl.evaluate scenario=layout scenario.world=path/to/world.yaml methods=[dwa,static_best,sfw_sac] \
#     checkpoint=models/sfw_sac_default/best.pt
defaults:
  - train
world: ""  # required: evaluate refuses an empty world with one line
num_scenarios: 128
seed: 1
include_world_scenarios: false
generator:
  holdout: []
