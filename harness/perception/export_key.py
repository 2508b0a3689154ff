"""What an exported detector graph depends on besides its checkpoint: the
exporter's graph version, the ONNX opset and the torch and torchvision
releases. Part of the name of every cached graph and load record
(harness/perception/runtime.py), so a changed exporter never meets a stale
file; read from the installed distributions, so that naming a cache file
needs no import of torch.
"""

from __future__ import annotations

from importlib import metadata

#: Bumped whenever the graph onnx_export.py builds changes, so that cached exports
#: of an older graph are never reused.
EXPORT_VERSION = 1
#: ONNX opset of the export. Chosen here: 17 is the oldest opset whose RoiAlign
#: takes coordinate_transformation_mode (torchvision's aligned=False is
#: "output_half_pixel", from opset 16) and is well inside what onnxruntime runs.
OPSET = 17


def versions() -> str:
    """The key's text: graph version, opset, torch and torchvision releases."""
    return f"v{EXPORT_VERSION}-opset{OPSET}-torch{metadata.version('torch')}-tv{metadata.version('torchvision')}"
