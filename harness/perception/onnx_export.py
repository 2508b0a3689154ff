"""The whole detector as one ONNX graph, for a CPU inference runtime.

torchvision's Faster R-CNN spends most of its inference time outside the
convolutions: anchor decoding, per-level top-k, proposal NMS, RoI Align and
box decoding run as many small torch calls from Python (12-14 ms of a 22 ms
frame on one thread). Exporting torchvision's own model works but keeps its
tracing fallbacks (every one of the 90k anchors decoded before the top-k, RoI
features merged by a scatter, a resize by 1.0): about 14 ms a frame in ONNX
Runtime, against about 9 ms for the graph below (one thread, L3 checkpoint,
measured here while writing it). ``ExportableFrcnn`` is a traceable
re-implementation of the same inference, sharing the trained modules
(backbone, RPN head, box head, predictor) and reproducing torchvision's
arithmetic step by step:

- input: the (1, 1, H, W) float32 image torch's transform makes from the
  CLAHE image (/255, the transform's mean/std: ``input_table``, applied by
  the runtime), zero-padded to its size_divisible; never rescaled (export
  refuses a size the model would rescale);
- RPN: objectness per level, its top ``pre_nms_top_n`` per level *before*
  the deltas are computed and decoded (both are per anchor, so computing
  them for the kept anchors only gives the same boxes), decode with the RPN
  box coder, clip, drop boxes under ``min_size``, NMS per level by
  torchvision's coordinate trick, keep ``post_nms_top_n``;
- RoI: torchvision's FPN level rule, RoI Align per level on that level's
  proposals (proposals re-ordered level by level: the order matters only for
  exact score ties);
- box head and predictor, class-1 decode with the RoI box coder, softmax,
  clip, score threshold, small boxes dropped, NMS, the top
  ``detections_per_img``.

Outputs: ``boxes`` (N, 4) float32 (x0, y0, x1, y1) in input pixels and
``scores`` (N,), highest first, N <= detections_per_img, as the torch model's
``boxes`` and ``scores`` for the same image. tests/perception/test_onnx.py
checks the two against each other on held-out renders of every shipped
checkpoint.
"""

from __future__ import annotations

import io
import time
import warnings

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F
from torchvision.models.detection.image_list import ImageList
from torchvision.ops import nms, roi_align

from harness.errors import HarnessError
from harness.perception.export_key import OPSET  # EXPORT_VERSION there too: bump it when this graph changes


class _Level(nn.Module):
    """One feature level's anchors, stored as torchvision's box coder derives
    them (widths, heights, centres), so decoding repeats its arithmetic.

    torchvision orders a level's anchors (H, W, A); the RPN head's outputs are
    (A, H, W). The anchors are stored here in the head's order, so the top-k
    runs on the objectness map as it is, without transposing it. Only the
    order of exactly tied scores can differ from torchvision's."""

    def __init__(self, anchors: torch.Tensor, n_anchors: int, height: int, width: int, k: int):
        super().__init__()
        anchors = anchors.reshape(height, width, n_anchors, 4).permute(2, 0, 1, 3).reshape(-1, 4)
        widths = anchors[:, 2] - anchors[:, 0]
        heights = anchors[:, 3] - anchors[:, 1]
        self.register_buffer("widths", widths)
        self.register_buffer("heights", heights)
        self.register_buffer("ctr_x", anchors[:, 0] + 0.5 * widths)
        self.register_buffer("ctr_y", anchors[:, 1] + 0.5 * heights)
        self.n_anchors = n_anchors  # anchors per position (A)
        self.cells = height * width
        self.k = k  # proposals kept per level before NMS

    def top_deltas(self, objectness: torch.Tensor, t: torch.Tensor, bbox_pred: nn.Conv2d):
        """(top-k logits, their (k, 4) deltas, their anchor indices) of one
        level's (1, A, H, W) objectness and (1, C, H, W) head features.

        The deltas come from the head's 1x1 ``bbox_pred`` conv applied to the
        k kept positions only (k x 4 x C products instead of the whole
        4A-channel map: 0.4 ms here); the same products, summed in another
        order, so equal to float rounding."""
        top, idx = objectness.reshape(-1).topk(self.k)
        a = torch.div(idx, self.cells, rounding_mode="floor")  # anchor j = a * HW + hw
        hw = idx - a * self.cells
        c = t.shape[1]
        feat = t.reshape(c, self.cells).index_select(1, hw).t()  # (k, C)
        w = bbox_pred.weight.reshape(self.n_anchors, 4, c).index_select(0, a)  # (k, 4, C)
        b = bbox_pred.bias.reshape(self.n_anchors, 4).index_select(0, a)
        return top, torch.matmul(w, feat.unsqueeze(-1)).squeeze(-1) + b, idx


def _decode(deltas: torch.Tensor, widths, heights, ctr_x, ctr_y, weights, clip: float) -> torch.Tensor:
    """torchvision's BoxCoder.decode_single for one class, the same operations in the same order."""
    wx, wy, ww, wh = weights
    dx, dy, dw, dh = deltas[:, 0], deltas[:, 1], deltas[:, 2], deltas[:, 3]
    if wx != 1.0:
        dx, dy, dw, dh = dx / wx, dy / wy, dw / ww, dh / wh
    dw = torch.clamp(dw, max=clip)
    dh = torch.clamp(dh, max=clip)
    pred_ctr_x = dx * widths + ctr_x
    pred_ctr_y = dy * heights + ctr_y
    half_w = 0.5 * (torch.exp(dw) * widths)
    half_h = 0.5 * (torch.exp(dh) * heights)
    return torch.stack((pred_ctr_x - half_w, pred_ctr_y - half_h, pred_ctr_x + half_w, pred_ctr_y + half_h), dim=1)


def _clip(boxes: torch.Tensor, height: int, width: int) -> torch.Tensor:
    x = boxes[:, 0::2].clamp(min=0.0, max=float(width))
    y = boxes[:, 1::2].clamp(min=0.0, max=float(height))
    return torch.stack((x[:, 0], y[:, 0], x[:, 1], y[:, 1]), dim=1)


def _not_small(boxes: torch.Tensor, min_size: float) -> torch.Tensor:
    """Indices of boxes at least ``min_size`` wide and high (torchvision's remove_small_boxes)."""
    ws, hs = boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1]
    return torch.where((ws >= min_size) & (hs >= min_size))[0]


def _batched_nms(boxes: torch.Tensor, scores: torch.Tensor, groups: torch.Tensor, iou: float) -> torch.Tensor:
    """torchvision's batched_nms as it runs here (its coordinate trick: the
    boxes of each group shifted apart by the largest coordinate + 1). The
    zero in the max keeps an empty set valid; the boxes are clipped, so >= 0."""
    top = torch.cat([boxes.reshape(-1), boxes.new_zeros(1)]).max()
    offsets = groups.to(boxes.dtype) * (top + 1.0)
    return nms(boxes + offsets[:, None], scores, iou)


class ExportableFrcnn(nn.Module):
    """The inference of a torchvision FasterRCNN (as built by
    harness.perception.model) for one fixed image size, in traceable form;
    see the module docstring. ``model`` must be in eval mode; its modules are
    shared, not copied."""

    def __init__(self, model: nn.Module, height: int, width: int):
        super().__init__()
        if model.training:
            raise ValueError("export needs the model in eval mode")
        t, rpn, rh = model.transform, model.rpn, model.roi_heads
        scale = min(min(t.min_size) / min(height, width), t.max_size / max(height, width))
        if scale != 1.0:
            raise HarnessError(f"onnx runtime: the model would rescale a {width}x{height} image (by {scale:.3g});"
                               " export handles unscaled images only (use runtime = \"torch\")")
        self.height, self.width = height, width
        div = t.size_divisible
        self.pad_h, self.pad_w = (-height) % div, (-width) % div
        input_table(model)  # refuses a model of other than one input channel
        self.backbone, self.rpn_head = model.backbone, rpn.head
        self.box_head, self.box_predictor = rh.box_head, rh.box_predictor
        pool = rh.box_roi_pool
        self.featmap_names = list(pool.featmap_names)
        pred = rpn.head.bbox_pred
        if not (isinstance(pred, nn.Conv2d) and pred.kernel_size == (1, 1) and pred.stride == (1, 1)
                and pred.groups == 1 and pred.bias is not None):
            raise HarnessError("onnx runtime: export expects the RPN head's bbox_pred to be a biased 1x1 conv")
        if rh.box_predictor.cls_score.out_features != 2:
            raise HarnessError("onnx runtime: export handles one object class (pad) plus background only")

        # Anchors, pooler scales and level mapper as torchvision derives them for this size.
        with torch.no_grad():
            x = torch.zeros(1, 1, height + self.pad_h, width + self.pad_w)
            feats = self._features(x)
            images = ImageList(x, [(height, width)])
            anchors = rpn.anchor_generator(images, list(feats.values()))[0]
            probe = torch.tensor([[0.0, 0.0, 32.0, 32.0]])
            pool(feats, [probe], [(height, width)])  # sets pool.scales and pool.map_levels
        objectness, _ = self.rpn_head(list(feats.values()))
        counts = [int(o.shape[1] * o.shape[2] * o.shape[3]) for o in objectness]
        pre_nms = rpn._pre_nms_top_n["testing"]
        self.levels = nn.ModuleList(
            _Level(a, int(o.shape[1]), int(o.shape[2]), int(o.shape[3]), min(pre_nms, n))
            for a, o, n in zip(anchors.split(counts), objectness, counts))
        self.rpn_weights, self.rpn_clip = tuple(rpn.box_coder.weights), rpn.box_coder.bbox_xform_clip
        self.rpn_min_size, self.rpn_score_thresh = rpn.min_size, rpn.score_thresh
        self.rpn_nms, self.rpn_post = rpn.nms_thresh, rpn._post_nms_top_n["testing"]
        self.scales = [float(s) for s in pool.scales]
        mapper = pool.map_levels
        self.k_min, self.k_max = mapper.k_min, mapper.k_max
        self.s0, self.lvl0, self.map_eps = mapper.s0, mapper.lvl0, mapper.eps
        self.output_size, self.sampling_ratio = tuple(pool.output_size), pool.sampling_ratio
        self.box_weights, self.box_clip = tuple(rh.box_coder.weights), rh.box_coder.bbox_xform_clip
        self.score_thresh, self.box_nms, self.det_per_img = rh.score_thresh, rh.nms_thresh, rh.detections_per_img

    def _features(self, x: torch.Tensor) -> dict:
        f = self.backbone(x)
        return {"0": f} if isinstance(f, torch.Tensor) else f

    def forward(self, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``image``: (1, 1, H, W) float32, the CLAHE image through ``input_table``."""
        x = image
        if self.pad_h or self.pad_w:
            x = F.pad(x, (0, self.pad_w, 0, self.pad_h))
        feats = self._features(x)
        head = self.rpn_head
        boxes_l, scores_l, group_l = [], [], []
        for i, (lvl, f) in enumerate(zip(self.levels, feats.values())):
            t = head.conv(f)  # torchvision's RPNHead and LightRPNHead: conv, then the two 1x1 convs
            top, d, idx = lvl.top_deltas(head.cls_logits(t), t, head.bbox_pred)
            b = _decode(d, lvl.widths[idx], lvl.heights[idx], lvl.ctr_x[idx], lvl.ctr_y[idx],
                        self.rpn_weights, self.rpn_clip)
            boxes_l.append(_clip(b, self.height, self.width))
            scores_l.append(torch.sigmoid(top))
            group_l.append(torch.full((lvl.k,), i, dtype=torch.int64))
        boxes, scores, group = torch.cat(boxes_l), torch.cat(scores_l), torch.cat(group_l)
        keep = _not_small(boxes, self.rpn_min_size)
        boxes, scores, group = boxes[keep], scores[keep], group[keep]
        if self.rpn_score_thresh > 0.0:  # torchvision's default 0.0 keeps every sigmoid
            keep = torch.where(scores >= self.rpn_score_thresh)[0]
            boxes, scores, group = boxes[keep], scores[keep], group[keep]
        keep = _batched_nms(boxes, scores, group, self.rpn_nms)[: self.rpn_post]
        proposals = boxes[keep]

        x_l = [feats[name] for name in self.featmap_names]
        if len(x_l) == 1:
            props_l = [proposals]
        else:
            area = (proposals[:, 2] - proposals[:, 0]) * (proposals[:, 3] - proposals[:, 1])
            target = torch.floor(self.lvl0 + torch.log2(torch.sqrt(area) / self.s0) + self.map_eps)
            target = torch.clamp(target, min=self.k_min, max=self.k_max) - self.k_min
            props_l = [proposals[torch.where(target == i)[0]] for i in range(len(x_l))]
        pooled = [
            roi_align(f, [p], output_size=self.output_size, spatial_scale=s, sampling_ratio=self.sampling_ratio)
            for f, p, s in zip(x_l, props_l, self.scales)]
        proposals = torch.cat(props_l)
        class_logits, box_regression = self.box_predictor(self.box_head(torch.cat(pooled)))

        p_w = proposals[:, 2] - proposals[:, 0]
        p_h = proposals[:, 3] - proposals[:, 1]
        boxes = _decode(box_regression[:, 4:8], p_w, p_h, proposals[:, 0] + 0.5 * p_w, proposals[:, 1] + 0.5 * p_h,
                        self.box_weights, self.box_clip)
        boxes = _clip(boxes, self.height, self.width)
        scores = F.softmax(class_logits, -1)[:, 1]
        keep = torch.where(scores > self.score_thresh)[0]
        boxes, scores = boxes[keep], scores[keep]
        keep = _not_small(boxes, 1e-2)  # torchvision's postprocess_detections constant
        boxes, scores = boxes[keep], scores[keep]
        keep = _batched_nms(boxes, scores, torch.ones_like(scores, dtype=torch.int64), self.box_nms)
        keep = keep[: self.det_per_img]
        return boxes[keep], scores[keep]


def input_table(model: nn.Module) -> np.ndarray:
    """(256,) float32: what torch feeds the backbone for each grey level, the
    division by 255 (runtime.image_tensor) and the transform's mean/std, in
    torch's own float32 arithmetic. The runtime applies it with one cv2.LUT
    (0.1 ms), exact; the same steps inside the graph cost 0.5 ms (four passes
    over the image) and a table look-up there 1.4 ms (ONNX Gather)."""
    t = model.transform
    if len(t.image_mean) != 1:
        raise HarnessError("onnx runtime: export handles one-channel (grayscale) models only")
    levels = torch.arange(256, dtype=torch.float32).div(255.0)
    mean = torch.as_tensor(t.image_mean, dtype=torch.float32)
    std = torch.as_tensor(t.image_std, dtype=torch.float32)
    return ((levels - mean) / std).numpy()


def export_onnx(model: nn.Module, height: int, width: int) -> tuple[bytes, float]:
    """(the ONNX model's bytes, seconds the export took) for ``model`` (eval
    mode, BatchNorm folded or not) at a fixed ``height`` x ``width``.
    Any failure is one HarnessError saying so."""
    t0 = time.perf_counter()
    try:
        module = ExportableFrcnn(model, height, width).eval()
        buf = io.BytesIO()
        with warnings.catch_warnings(), torch.no_grad():
            warnings.simplefilter("ignore")  # tracer and deprecation notices: the graph is checked by tests
            torch.onnx.export(module, (torch.zeros(1, 1, height, width),), buf, dynamo=False,
                              opset_version=OPSET, input_names=["image"], output_names=["boxes", "scores"],
                              do_constant_folding=True)
    except HarnessError:
        raise
    except Exception as e:  # noqa: BLE001 - any exporter failure is reported the same way
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise HarnessError(f"onnx export failed ({type(e).__name__}: {msg}); "
                           "set detector_options.runtime = \"torch\" to run without it") from None
    return buf.getvalue(), time.perf_counter() - t0
