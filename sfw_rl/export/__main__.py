"""``python -m sfw_rl.export checkpoint=<run folder | checkpoints/ | .pt> format=onnx|torchscript``.

Writes ``policy.onnx`` (or ``policy.pt``), the sidecar ``policy.json`` and ``nav2/{sfw,dwa,static_best}.yaml``
to ``out_dir`` (default: the run folder, ``outputs/export/<time>``), then checks the exported file against
the torch actor on ``check`` random raw observations and prints the largest difference. Bad input fails with
one line on stderr and exit status 2, like the other apps.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import hydra
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from sfw_rl.config import reject_unknown_keys, user_message
from sfw_rl.runs.checkpoint import CheckpointError
from sfw_rl.runs.run_folder import discard_run_dir

from .exporter import ExportConfig, export
from .runtime import ExportError

ConfigStore.instance().store(name="export_schema", node=ExportConfig)


@hydra.main(version_base="1.3", config_path="../../conf", config_name="export")
def main(dcfg: DictConfig) -> None:
    hydra_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        cfg: ExportConfig = OmegaConf.to_object(dcfg)  # type: ignore[assignment]
        reject_unknown_keys(cfg)
        cfg.validate()
        out = Path(cfg.out_dir) if cfg.out_dir else hydra_dir
        summary = export(cfg, out)
    except (ValueError, CheckpointError, ExportError, KeyError, OmegaConfBaseException) as e:
        discard_run_dir(hydra_dir)
        print(f"export: {user_message(e)}", file=sys.stderr)
        sys.exit(2)
    if out.resolve() != hydra_dir.resolve():  # written elsewhere: Hydra's own folder would stay behind empty
        discard_run_dir(hydra_dir)
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
