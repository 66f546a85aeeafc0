# Collection: multi_sync
kind: multi_sync
frames_per_batch: 256
total_frames: 100000
workers: 2
