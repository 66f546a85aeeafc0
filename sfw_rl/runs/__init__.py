"""What a training run writes and how it is read back: checkpoints (``checkpoint``: atomic save, load with
one-line errors, run-folder resolution), the policy a checkpoint holds (``policy_io``) and the scalar
loggers (``logging_utils``)."""
