"""Turn a ``scenario`` config into the list of scenarios env rows are drawn from."""

from __future__ import annotations

from sfw_rl.sim.world import Scenario, World


def build_scenarios(world: World, cfg) -> list[str | Scenario]:
    """Named scenarios of ``world`` (all when none named) plus ``cfg.generated`` generated ones."""
    chosen: list[str | Scenario] = list(cfg.names) or ([] if cfg.generated else list(world.scenarios))
    for name in chosen:
        world.scenario(name)  # fails early, naming the world file, for a typo
    if cfg.generated:
        from sfw_rl.worlds.generator import GeneratorConfig, ScenarioGenerator

        gen = ScenarioGenerator(world, GeneratorConfig())
        chosen += gen.sample(cfg.generated, seed=cfg.generator_seed)
    return chosen
