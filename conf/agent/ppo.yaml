# PPO through TorchRL's ClipPPOLoss + GAE (sfw_rl/agent/ppo.py): on-policy, no replay buffer; each collected
# batch is learnt from agent.ppo.epochs times in minibatches. Needs a synchronous collector (not multi_async)
# and long batches (experiment ppo_default: 2,048 frames).
algorithm: ppo
