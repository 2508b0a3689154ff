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
image size and ``versions()``, so a campaign's spawned workers load the graph
instead of exporting it again and a retrained checkpoint or a changed exporter
never meets a stale file. Chosen here: the user's cache rather than beside the
checkpoint, so models/ stays read-only and git sees nothing. A cache that
cannot be written is skipped (the export is then done once per process).

Beside the graphs, a checkpoint that torch has loaded in full (its weights fit
the architecture it declares) leaves a *load record* named by its sha256 and
``versions()``: its model size, meta and input table (``checkpoint_record``).
With a record and a graph for the same bytes, the onnx runtime is made without
importing torch (``warm_onnx_runner``): a campaign's preflight, ``--explain``
and its workers pay torch's import (seconds) only the first time a checkpoint
version is met. Any other bytes, a corrupt file's included, have no record and
are loaded by torch, which names what is wrong.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from harness.errors import HarnessError
from harness.perception.export_key import versions
from harness.perception.provenance import file_sha256

RUNTIMES = ("onnx", "torch")


def cache_root() -> Path:
    """The harness's cache folder: ``$HARNESS_CACHE_DIR``, else ``$XDG_CACHE_HOME/harness``, else ``~/.cache/harness``."""
    root = os.environ.get("HARNESS_CACHE_DIR")
    if not root:
        xdg = os.environ.get("XDG_CACHE_HOME")
        root = str(Path(xdg) / "harness") if xdg else str(Path.home() / ".cache" / "harness")
    return Path(root)


def cache_dir() -> Path:
    """Folder of the exported graphs (see the module docstring)."""
    return cache_root() / "onnx"


def image_tensor(gray: np.ndarray):
    """(H, W) uint8 -> (1, H, W) float32 torch tensor in [0, 1]."""
    import torch

    return torch.from_numpy(np.ascontiguousarray(gray)).to(torch.float32).div_(255.0).unsqueeze(0)


class TorchRunner:
    """torchvision's FasterRCNN in eval mode; threads are torch's global setting."""

    name = "torch"

    def __init__(self, model):
        self.model = model

    def __call__(self, gray: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        import torch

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
_records: dict[tuple, tuple[str, dict | None]] = {}


def _file_key(p: Path) -> tuple[str, int, int]:
    st = p.stat()
    return (str(p), st.st_mtime_ns, st.st_size)


def _graph_file(sha: str, height: int, width: int) -> Path:
    return cache_dir() / f"{sha}-{width}x{height}-{versions()}.onnx"


def _record_file(sha: str) -> Path:
    return cache_dir() / f"{sha}-{versions()}.json"


def write_checkpoint_record(path: str | Path, sha: str, cfg, meta: dict, table: np.ndarray) -> bool:
    """Leave the load record of checkpoint ``path`` (its bytes' sha256 ``sha``), which torch has just
    loaded in full (module docstring); False where the cache cannot be written."""
    p = Path(path).resolve()
    record = {"sha256": sha, "min_size_px": int(cfg.min_size_px), "max_size_px": int(cfg.max_size_px),
              "meta": meta, "input_table": np.asarray(table, np.float32).tolist()}
    ok = _write_atomic(_record_file(sha), json.dumps(record).encode())
    _records[_file_key(p)] = (sha, record)
    return ok


def checkpoint_record(path: str | Path) -> dict | None:
    """The load record of the checkpoint file at ``path`` (its bytes' sha256
    decides), or None where these bytes were never loaded by torch here."""
    p = Path(path).resolve()
    if not p.is_file():
        return None
    key = _file_key(p)
    hit = _records.get(key)
    if hit is None:
        sha, record = file_sha256(p), None
        try:
            record = json.loads(_record_file(sha).read_text())
        except (OSError, ValueError):
            record = None
        if not (isinstance(record, dict) and record.get("sha256") == sha
                and {"min_size_px", "max_size_px", "meta", "input_table"} <= set(record)):
            record = None
        hit = _records[key] = (sha, record)
    return hit[1]


def warm_onnx_runner(path: str | Path, height: int | None = None, width: int | None = None,
                     threads: int = 1) -> tuple[OnnxRunner, dict] | None:
    """(runner, load record) of checkpoint ``path`` without importing torch,
    where a load record and an exported graph of these bytes are in the cache;
    None otherwise (then ``onnx_runner`` loads it with torch). ``height`` and
    ``width`` default to the model's own size."""
    record = checkpoint_record(path)
    if record is None:
        return None
    h, w = height or record["min_size_px"], width or record["max_size_px"]
    p = Path(path).resolve()
    key = (*_file_key(p), h, w, threads)
    if key in _runners:
        return _runners[key], record
    file = _graph_file(record["sha256"], h, w)
    try:
        runner = OnnxRunner(file.read_bytes(), np.asarray(record["input_table"], np.float32), h, w, threads)
    except Exception:  # noqa: BLE001 - a missing or damaged cache file: the torch path exports it again
        return None
    runner.cache_file = file
    _runners[key] = runner
    return runner, record


def onnx_runner(path: str | Path, height: int = 480, width: int = 640, threads: int = 1,
                use_cache: bool = True) -> OnnxRunner:
    """The OnnxRunner of checkpoint ``path`` for ``height`` x ``width`` images:
    from this process's memo, else the disk cache, else a fresh export (then
    cached, with the checkpoint's load record). ``use_cache=False`` always
    exports and touches no cache. Any failure (bad checkpoint, export,
    runtime) is one HarnessError."""
    from harness.perception.checkpoint import cached_model
    from harness.perception.onnx_export import export_onnx, input_table

    model, cfg, meta = cached_model(path)  # a missing or corrupt checkpoint fails here, naming it
    p = Path(path).resolve()
    key = (*_file_key(p), height, width, threads)
    if use_cache and key in _runners:
        return _runners[key]
    table, sha = input_table(model), file_sha256(p)
    if use_cache:
        write_checkpoint_record(p, sha, cfg, meta, table)
    file = _graph_file(sha, height, width)
    graph, export_s = None, None
    if use_cache and file.is_file():
        try:
            graph = file.read_bytes()
            runner = OnnxRunner(graph, table, height, width, threads)
        except Exception:  # noqa: BLE001 - a damaged cache file is exported again, not fatal
            graph = None
    if graph is None:
        graph, export_s = export_onnx(model, height, width)
        try:
            runner = OnnxRunner(graph, table, height, width, threads)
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
