# Training scenarios (the default for training): 1,000 generated in the paper's first world plus its
# hand-made training scenarios, the test episodes ep01-ep06 of that world held out. Every value is the
# schema's default (sfw_rl.worlds.ScenarioConfig / GeneratorConfig, keys documented in docs/worlds.md), so
# this file holds nothing; validation.yaml extends it.
# The composed values: python -m sfw_rl.train --cfg job --package scenario
{}
