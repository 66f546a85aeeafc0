# Collection with TorchRL's Collector over one batched env in this process.
# frames_per_batch, total_frames and workers keep the defaults of sfw_rl/config.py:CollectorConfig.
kind: single
