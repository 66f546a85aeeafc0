# Ranges of the agent's action, order [distance, heading, velocity, costmap, social] (paper Table 1).
low: [0.1, 0.1, 0.1, 0.5, 0.5]
high: [1.5, 1.0, 1.0, 3.0, 3.0]
initial: [1.0, 0.6, 0.8, 2.0, 2.0]
