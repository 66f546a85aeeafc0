"""A trained SFW-SAC policy out to a robot: ``python -m sfw_rl.export checkpoint=<run> format=onnx|torchscript``.

:class:`WeightPolicy` (``runtime.py``) runs the exported file with plain onnxruntime or torch and no
TorchRL; the exporter (``exporter.py``, the Hydra app in ``__main__.py``) needs the training stack.
"""

from .runtime import ExportError, WeightPolicy

__all__ = ["ExportError", "WeightPolicy"]
