# @package _global_
# No suite: evaluate the scenarios selected by the `scenario` group.
