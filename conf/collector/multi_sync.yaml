# Collection with TorchRL's MultiSyncCollector (`workers` processes, batches gathered together).
# frames_per_batch, total_frames and workers keep the defaults of sfw_rl/config.py:CollectorConfig.
kind: multi_sync
