# RL env (sfw_rl/envs/config.py:EnvConfig): one agent step = agent_period seconds (2 Hz).
batch_size: 16
agent_period: 0.5
people_observed: 4
people_range: 5.0
