# Collection with TorchRL's MultiAsyncCollector (`workers` processes, batches as they come).
# frames_per_batch, total_frames and workers keep the defaults of sfw_rl/config.py:CollectorConfig.
kind: multi_async
