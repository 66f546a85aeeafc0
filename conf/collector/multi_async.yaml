# Collection: multi_async
kind: multi_async
frames_per_batch: 256
total_frames: 100000
workers: 2
