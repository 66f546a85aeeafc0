"""Weight sets named once for every module: the planner's default, the DWA baseline and the tuned static set.

Order of every weight vector: [distance, heading, velocity, costmap, social] (``WEIGHT_NAMES``).
"""

from __future__ import annotations

WEIGHT_NAMES = ("distance", "heading", "velocity", "costmap", "social")

# the paper's static SFW weights (its "Controller parameters" table)
SFW_WEIGHTS = (1.0, 0.6, 0.8, 2.0, 2.0)
# DWA is the same planner without the social term
DWA_WEIGHTS = (*SFW_WEIGHTS[:4], 0.0)
# best fixed weights of a planner.weights sweep on the training world's hand-made scenarios
# (scenario=train_named, 2 runs each; the command: README "The navigation stack before and after this round's
# planner changes", under "static_best re-tuned"); never tuned on the test episodes
STATIC_BEST_WEIGHTS = (1.5, 0.3, 1.0, 1.0, 1.0)
