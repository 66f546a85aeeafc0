# SAC: twin Q, 2 x 256 MLPs, TanhNormal actor, learned temperature; the update is TorchRL SACLoss v2 written
# over plain tensors (sfw_rl/agent/sac.py). Every value's default and meaning: sfw_rl/agent/config.py.
algorithm: sac
