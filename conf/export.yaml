# Root config of `python -m sfw_rl.export`, typed by sfw_rl/export/exporter.py:ExportConfig.
#   python -m sfw_rl.export checkpoint=outputs/sac_default/<run> format=onnx
#   python -m sfw_rl.export checkpoint=outputs/sac_default/<run>/checkpoints/latest.pt format=torchscript out_dir=deploy/
defaults:
  - export_schema
  - _self_

checkpoint: null
format: onnx
out_dir: null      # default: the run folder below
opset: 17
check: 1000        # random raw observations to compare the exported file with the torch actor on
# static_best (written to nav2/static_best.yaml) defaults to sfw_rl.constants.STATIC_BEST_WEIGHTS

hydra:
  run:
    dir: outputs/export/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
