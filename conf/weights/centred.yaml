# Action ranges centred on the best static weights (sfw_rl/constants.py:STATIC_BEST_WEIGHTS, tuned on
# training scenarios): the squashed actor's mean action is the middle of each range, so an untrained or
# unsure policy starts from the best fixed set instead of from the middle of the paper's ranges, and
# learning has only to find where to move away from it. Order [distance, heading, velocity, costmap, social].
low: [0.75, 0.1, 0.5, 0.5, 0.0]
high: [2.25, 0.5, 1.5, 1.5, 2.0]
initial: [1.5, 0.3, 1.0, 1.0, 1.0]
