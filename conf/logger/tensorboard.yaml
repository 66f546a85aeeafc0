backend: tensorboard
progress: true
