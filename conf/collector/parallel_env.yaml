# Collection with TorchRL's Collector over a ParallelEnv of `workers` env processes.
# frames_per_batch, total_frames and workers keep the defaults of sfw_rl/config.py:CollectorConfig.
kind: parallel_env
