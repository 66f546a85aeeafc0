# DWA baseline: the SFW planner with the social weight 0 (paper: "the same implementation of the SFW
# planner ... setting the social cost to zero"). Every other key comes from conf/planner/sfw.yaml.
defaults:
  - sfw
  - _self_

name: dwa
weights: [1.0, 0.6, 0.8, 2.0, 0.0]   # social weight 0: the DWA baseline
