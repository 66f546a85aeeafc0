"""Training entry point. Until the SAC agent lands, this runs the simulator on the default world and
says so: it does not pretend to train."""

from __future__ import annotations

import sys

import torch

from sfw_rl.sim.config import SimConfig
from sfw_rl.sim.simulator import Simulator
from sfw_rl.sim.world import load_world


def main() -> None:
    print("sfw_rl.train: the SAC agent is not built yet; running the simulator on the default world instead.",
          f"(args: {' '.join(sys.argv[1:])})")
    world = load_world("default")
    sim = Simulator(world, SimConfig(), batch_size=len(world.scenarios))
    sim.reset(scenario=torch.arange(len(world.scenarios)))
    while not sim.state.done.all():
        sim.step(torch.zeros(sim.batch_size, 2))
    print(f"simulated {int(sim.state.steps.max())} steps of {len(world.scenarios)} scenarios; no training done.")


if __name__ == "__main__":
    main()
