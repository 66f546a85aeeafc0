"""Shared fixtures: small worlds built in code, so tests never depend on map files changing."""

import pytest
import torch

from sfw_rl.sim.world import parse_world

torch.set_num_threads(1)  # small tensors: threads cost more than they give, and stall under load


def room_world(size: float = 10.0, scenarios: dict | None = None, **extra) -> dict:
    """A closed square room [0, size]^2 as a world mapping."""
    s = size
    data = {
        "name": "room",
        "bounds": [0.0, 0.0, s, s],
        "walls": [{"points": [[0, 0], [s, 0], [s, s], [0, s]], "closed": True}],
        "scenarios": scenarios or {
            "empty": {"robot": {"start": [1.0, s / 2, 0.0], "goal": [s - 1.0, s / 2]}},
        },
    }
    data.update(extra)
    return data


@pytest.fixture
def room():
    return parse_world(room_world(), source="room.yaml")
