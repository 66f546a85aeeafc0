# TD3 through TorchRL's TD3Loss (sfw_rl/agent/td3.py): deterministic tanh actor in the unit box, twin Q,
# target-policy smoothing, actor and targets updated every agent.td3.policy_delay critic steps. Same replay
# buffer, collectors, warm-up and decaying random exploration as SAC, plus Gaussian action noise.
algorithm: td3
