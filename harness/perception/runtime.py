"""Inference runtimes of the frcnn detector: ``torch`` (torchvision's model
as trained) and ``onnx`` (the same inference exported by onnx_export.py and
run by ONNX Runtime on the CPU), behind one call::

    boxes, scores = runner(gray)   # (N, 4) float32 x0, y0, x1, y1; (N,) highest first

Torch stays the training runtime and the reference; onnx gives the same
boxes (tests/perception/test_onnx.py) 2.5-3 times faster on one thread
(``harness bench detector``, measured while writing this), because the RPN, RoI and NMS steps run inside the runtime instead of
as Python-side torch calls.

The ONNX graph is made from the checkpoint (.pt) when it is loaded, never
committed: the checkpoint stays the one source of truth. It is kept in memory
once per process and checkpoint version, and on disk in ``cache_dir()``
(``$HARNESS_CACHE_DIR``, else ``$XDG_CACHE_HOME/harness``, else
``~/.cache/harness``, then ``onnx/``), named by the checkpoint's sha256, the
image size and onnx_export.versions(), so a campaign's spawned workers load
the graph instead of exporting it again and a retrained checkpoint or a
changed exporter never meets a stale file. Chosen here: the user's cache
rather than beside the checkpoint, so models/ stays read-only and git sees
nothing. A cache that cannot be written is skipped (the export is then done
once per process).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import torch

from harness.errors import HarnessError
from harness.perception.provenance import file_sha256

RUNTIMES = ("onnx", "torch")


def cache_dir() -> Path:
    """Folder of the exported graphs (see the module docstring)."""
    root = os.environ.get("HARNESS_CACHE_DIR")
    if not root:
        xdg = os.environ.get("XDG_CACHE_HOME")
        root = str(Path(xdg) / "harness") if xdg else str(Path.home() / ".cache" / "harness")
    return Path(root) / "onnx"


def image_tensor(gray: np.ndarray) -> torch.Tensor:
    """(H, W) uint8 -> (1, H, W) float32 in [0, 1]."""
    return torch.from_numpy(np.ascontiguousarray(gray)).to(torch.float32).div_(255.0).unsqueeze(0)


class TorchRunner:
    """torchvision's FasterRCNN in eval mode; threads are torch's global setting."""

    name = "torch"

    def __init__(self, model: torch.nn.Module):
        self.model = model

    def __call__(self, gray: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        with torch.inference_mode():
            out = self.model([image_tensor(gray)])[0]
        return out["boxes"].numpy(), out["scores"].numpy()


class OnnxRunner:
    """An ONNX Runtime session of an exported detector graph for one image size.

    ``threads``: intra-op threads (inter-op is always 1: the graph is one
    chain); 1 by default since a campaign runs one episode per core; 0 leaves
    ONNX Runtime's own default (all cores)."""

    name = "onnx"

    def __init__(self, graph: bytes, table: np.ndarray, height: int, width: int, threads: int = 1):
        ort = _onnxruntime()
        so = ort.SessionOptions()
        so.intra_op_num_threads = int(threads)
        so.inter_op_num_threads = 1
        so.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        # ORT_ENABLE_ALL: measured 8.7 ms a frame against 15-16 ms at BASIC or EXTENDED (its NCHWc conv layout)
        so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        so.log_severity_level = 3  # errors only: its warnings about unused initialisers are noise here
        t0 = time.perf_counter()
        self.session = ort.InferenceSession(graph, so, providers=["CPUExecutionProvider"])
        self.session_s = time.perf_counter() - t0
        self.table = np.ascontiguousarray(table, dtype=np.float32)
        self.height, self.width = height, width
        self.export_s: float | None = None  # set by onnx_runner when it exported
        self.cache_file: Path | None = None

    def __call__(self, gray: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        import cv2

        if gray.shape != (self.height, self.width) or gray.dtype != np.uint8:
            raise HarnessError(f"onnx runtime: graph exported for {self.width}x{self.height} uint8 images, "
                               f"got {gray.shape} {gray.dtype}")
        x = cv2.LUT(gray, self.table).reshape(1, 1, self.height, self.width)
        boxes, scores = self.session.run(None, {"image": x})
        return boxes, scores


def _onnxruntime():
    try:
        import onnxruntime
    except ImportError:
        raise HarnessError("onnx runtime: the onnxruntime package is not installed "
                           "(pip install onnxruntime, or set detector_options.runtime = \"torch\")") from None
    return onnxruntime


def _write_atomic(path: Path, data: bytes) -> bool:
    """Write ``data`` to ``path`` via a temporary file and a rename (workers may race); False if it cannot."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        tmp.write_bytes(data)
        os.replace(tmp, path)
        return True
    except OSError:
        return False


_runners: dict[tuple, OnnxRunner] = {}


def onnx_runner(path: str | Path, height: int = 480, width: int = 640, threads: int = 1,
                use_cache: bool = True) -> OnnxRunner:
    """The OnnxRunner of checkpoint ``path`` for ``height`` x ``width`` images:
    from this process's memo, else the disk cache, else a fresh export (then
    cached). ``use_cache=False`` always exports and touches no cache. Any
    failure (bad checkpoint, export, runtime) is one HarnessError."""
    from harness.perception.checkpoint import cached_model
    from harness.perception.onnx_export import export_onnx, input_table, versions

    model, _, _ = cached_model(path)  # a missing or corrupt checkpoint fails here, naming it
    p = Path(path).resolve()
    st = p.stat()
    key = (str(p), st.st_mtime_ns, st.st_size, height, width, threads)
    if use_cache and key in _runners:
        return _runners[key]
    file = cache_dir() / f"{file_sha256(p)}-{width}x{height}-{versions()}.onnx"
    graph, export_s = None, None
    if use_cache and file.is_file():
        try:
            graph = file.read_bytes()
            runner = OnnxRunner(graph, input_table(model), height, width, threads)
        except Exception:  # noqa: BLE001 - a damaged cache file is exported again, not fatal
            graph = None
    if graph is None:
        graph, export_s = export_onnx(model, height, width)
        try:
            runner = OnnxRunner(graph, input_table(model), height, width, threads)
        except HarnessError:
            raise
        except Exception as e:  # noqa: BLE001 - onnxruntime raises its own exception types
            raise HarnessError(f"checkpoint {path}: onnxruntime cannot load its exported graph "
                               f"({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}); "
                               "set detector_options.runtime = \"torch\"") from None
        if use_cache and _write_atomic(file, graph):
            runner.cache_file = file
        runner.export_s = export_s
    else:
        runner.cache_file = file
    if use_cache:
        _runners[key] = runner
    return runner


def make_runner(runtime: str, path: str | Path, height: int = 480, width: int = 640, threads: int = 1):
    """The runner of ``runtime`` ("onnx" or "torch") for checkpoint ``path``."""
    from harness.perception.checkpoint import cached_model

    if runtime == "torch":
        return TorchRunner(cached_model(path)[0])
    if runtime == "onnx":
        return onnx_runner(path, height, width, threads)
    raise HarnessError(f"runtime {runtime!r}: expected one of {', '.join(RUNTIMES)}")
