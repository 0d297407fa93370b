"""A model's weights to and from safetensors, with the configuration in the metadata.

The file holds the model's state_dict (parameters and frozen-BN running
statistics, float32) and "__metadata__": {"format": "sphereocc",
"sphereocc_config": <Config JSON>, "sphereocc_provenance": <where the values
come from>}. The provenance is `model.provenance`: init.initialise sets
"untrained: seeded initialisation (seed N)", the converter "converted from
<checkpoint>", load keeps the file's ("unknown" when it has none).
"""
import torch

from . import config as config_module
from . import weights
from .model import SphereOcc


def save(path, model):
    """Writes `model`'s state_dict and config to `path`."""
    weights.write(path, model.state_dict(), {"format": "sphereocc", "sphereocc_config": model.config.to_json(),
                                             "sphereocc_provenance": getattr(model, "provenance", "unknown")})


def check_names(model, tensors, source):
    """Raises ValueError listing missing, unexpected and wrongly shaped tensors of `source`."""
    expected = model.state_dict()
    problems = [f"missing tensor '{k}' {list(v.shape)}" for k, v in expected.items() if k not in tensors]
    problems += [f"unexpected tensor '{k}'" for k in tensors if k not in expected]
    problems += [f"tensor '{k}' has shape {list(tensors[k].shape)}, expected {list(v.shape)}"
                 for k, v in expected.items() if k in tensors and tuple(tensors[k].shape) != tuple(v.shape)]
    if problems:
        raise ValueError(f"{source}: " + "; ".join(problems))


def load(path, config=None):
    """Returns: the SphereOcc model stored in `path` (its config from the file unless `config` is given).

    Raises ValueError (WeightsError) naming the file for a malformed file, a
    missing or invalid config, and missing, unexpected or misshaped tensors.
    """
    tensors, metadata = weights.read(path)
    if config is None:
        if "sphereocc_config" not in metadata:
            raise weights.WeightsError(f"{path}: no sphereocc_config in __metadata__; pass --config")
        try:
            config = config_module.Config.from_json(metadata["sphereocc_config"])
        except (ValueError, TypeError) as e:
            raise weights.WeightsError(f"{path}: sphereocc_config: {e}") from None
    model = SphereOcc(config)
    check_names(model, tensors, path)
    for k, v in tensors.items():
        if v.dtype != torch.float32:
            raise weights.WeightsError(f"{path}: tensor '{k}' is {v.dtype}, expected float32")
    model.load_state_dict(tensors, strict=True)
    model.provenance = metadata.get("sphereocc_provenance", "unknown")
    return model.eval()
