# @package _global_
# The smoke run (under a minute) with TD3 instead of SAC.
defaults:
  - smoke
  - override /agent: td3
name: td3_smoke
