# SFW planner: every value is the schema's default (sfw_rl/planner/config.py:PlannerConfig, each field
# explained there: the paper's "Controller parameters" table and, where the paper is silent, the published
# planner's config; docs/planner.md). A group file holds only what differs from the schema, and the SFW
# planner is the default, so this one is empty; dwa.yaml sets the social weight to 0.
# The composed values: python -m sfw_rl.train --cfg job --package planner
{}
