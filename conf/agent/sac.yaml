# SAC (TorchRL SACLoss, twin Q, 2 x 256 MLPs, TanhNormal actor).
hidden: [256, 256]
lr: 3.0e-4
gamma: 0.99
tau: 0.005
alpha_init: 0.2
fixed_alpha: false
batch_size: 256
buffer_size: 1000000
updates_per_batch: 16
warmup_frames: 2000
random_prob: 0.3
random_decay_frames: 20000
actor_max_grad_norm: 10.0  # gradient-norm clipping per network (0 = off)
critic_max_grad_norm: 10.0
n_steps: 1  # n-step returns (TorchRL MultiStep on each collected batch); 1 = one-step TD, as before
compile: false  # torch.compile the update's loss; on one CPU thread it pays at small batches (README)
cudagraphs: false  # CUDA only: capture the compiled step in a CUDA graph
