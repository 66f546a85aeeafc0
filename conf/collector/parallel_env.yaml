# Collection: parallel_env
kind: parallel_env
frames_per_batch: 256
total_frames: 100000
workers: 2
