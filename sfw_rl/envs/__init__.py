"""TorchRL environments around the simulator and the SFW planner."""
