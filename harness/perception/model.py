"""The paper's detector architecture, sized for a CPU: torchvision's
FasterRCNN (region proposal network with anchors, RoI Align, a two-layer box
head, NMS) on a small depthwise-separable backbone.

Feature levels: a stride-16 map with dilated blocks (its receptive field
spans the image, so a pad filling the frame 1 m up is seen whole) and, with
``fine_level``, a stride-8 map for small pads (a 0.5 m box from 12 m is about
25 px, two cells at stride 16): the stride-8 backbone features plus the
upsampled stride-16 map (a one-step feature pyramid). Anchors below 96 px sit
on the stride-8 level, the rest on the stride-16 level; RoI Align picks the
level by box size (torchvision's FPN rule).

Input: a batch of (1, H, W) float tensors in [0, 1], the CLAHE grayscale image
(harness.perception.preprocess). The internal transform normalises with one
mean/std and never rescales a 640x480 image (min_size = 480, max_size = 640).
Output boxes are (x0, y0, x1, y1) in input pixels; class 1 is "pad".
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import torch
from torch import nn
from torch.nn import functional as F
from torchvision.models.detection import FasterRCNN
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.faster_rcnn import TwoMLPHead
from torchvision.ops import MultiScaleRoIAlign

from harness.config import spec_field


@dataclass(frozen=True)
class ModelConfig:
    """Architecture of the detector; saved with every checkpoint.

    width: channels of every feature map.
    anchor_sizes_px: anchor side lengths (sqrt of area), pixels at input scale;
        with ``fine_level`` the first half of them (an equal count per level)
        sit on the stride-8 level.
    anchor_ratios: anchor height/width ratios.
    dilations: dilation of each stride-16 block after the last downsampling.
    fine_level: add the stride-8 level (see the module docstring).
    """

    width: int = spec_field(64, lo=8, hi=512)
    dilations: tuple[int, ...] = (2, 4, 8)
    fine_level: bool = True
    anchor_sizes_px: tuple[int, ...] = (24, 40, 64, 96, 192, 384)
    anchor_ratios: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 4.0)
    box_head_dim: int = spec_field(128, lo=16, hi=2048)
    min_size_px: int = spec_field(480, lo=32, hi=4096)
    max_size_px: int = spec_field(640, lo=32, hi=4096)
    rpn_pre_nms_train: int = 600
    rpn_post_nms_train: int = 300
    rpn_pre_nms_test: int = 150
    rpn_post_nms_test: int = 50
    rpn_batch: int = 128
    roi_batch: int = 64
    detections_per_img: int = 5
    score_thresh: float = 0.05


def _conv_bn(cin: int, cout: int, stride: int, groups: int = 1, k: int = 3, dilation: int = 1) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, k, stride, dilation * (k // 2), dilation=dilation, groups=groups, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
    )


def _dw_block(cin: int, cout: int, stride: int, dilation: int = 1) -> nn.Sequential:
    """Depthwise 3x3 (optionally dilated) then pointwise 1x1 (MobileNet-v1 style)."""
    return nn.Sequential(_conv_bn(cin, cin, stride, groups=cin, dilation=dilation), _conv_bn(cin, cout, 1, k=1))


class SmallBackbone(nn.Module):
    """Grayscale (1 channel) to a stride-16 feature map of ``width`` channels
    or, with ``fine_level``, to {"0": stride 8, "1": stride 16}."""

    def __init__(self, width: int = 64, dilations: tuple[int, ...] = (2, 4, 8), fine_level: bool = True):
        super().__init__()
        w = width
        self.fine_level = fine_level
        self.stem = nn.Sequential(
            _conv_bn(1, 16, 2),  # /2
            _dw_block(16, 24, 2),  # /4
            _dw_block(24, 32, 1),
            _dw_block(32, 48, 2),  # /8
            _dw_block(48, 48, 1),
        )
        self.coarse = nn.Sequential(_dw_block(48, w, 2), *[_dw_block(w, w, 1, d) for d in dilations])  # /16
        if fine_level:
            self.lateral = _conv_bn(48, w, 1, k=1)
            self.smooth = _dw_block(w, w, 1)
        self.out_channels = w

    def forward(self, x: torch.Tensor):
        f8 = self.stem(x)
        f16 = self.coarse(f8)
        if not self.fine_level:
            return f16
        up = F.interpolate(f16, size=f8.shape[-2:], mode="nearest")
        return OrderedDict([("0", self.smooth(self.lateral(f8) + up)), ("1", f16)])


class LightRPNHead(nn.Module):
    """torchvision's RPN head with the 3x3 conv made depthwise-separable, so
    that running it on the stride-8 map stays cheap; shared by all levels."""

    def __init__(self, channels: int, anchors: int):
        super().__init__()
        self.conv = _dw_block(channels, channels, 1)
        self.cls_logits = nn.Conv2d(channels, anchors, 1)
        self.bbox_pred = nn.Conv2d(channels, 4 * anchors, 1)
        for layer in (self.cls_logits, self.bbox_pred):
            nn.init.normal_(layer.weight, std=0.01)
            nn.init.constant_(layer.bias, 0)

    def forward(self, x: list[torch.Tensor]) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
        feats = [self.conv(f) for f in x]
        return [self.cls_logits(t) for t in feats], [self.bbox_pred(t) for t in feats]


def anchor_levels(sizes, fine_level: bool) -> tuple[tuple[int, ...], ...]:
    """Anchor sizes per feature level: all on stride 16, or with ``fine_level``
    the first half on stride 8 and the rest on stride 16."""
    sizes = tuple(sizes)
    if not fine_level:
        return (sizes,)
    if len(sizes) % 2:
        raise ValueError("fine_level needs an even number of anchor sizes (half per level)")
    half = len(sizes) // 2
    return sizes[:half], sizes[half:]


def build_model(cfg: ModelConfig | None = None) -> FasterRCNN:
    """A freshly initialised detector (no pretrained weights exist here)."""
    cfg = cfg or ModelConfig()
    backbone = SmallBackbone(cfg.width, tuple(cfg.dilations), cfg.fine_level)
    levels, ratios = anchor_levels(cfg.anchor_sizes_px, cfg.fine_level), tuple(cfg.anchor_ratios)
    anchors = FixedAnchorGenerator(sizes=levels, aspect_ratios=(ratios,) * len(levels))
    roi = MultiScaleRoIAlign(featmap_names=[str(i) for i in range(len(levels))], output_size=7, sampling_ratio=2)
    extra = {}
    if cfg.fine_level:
        extra["rpn_head"] = LightRPNHead(cfg.width, len(levels[0]) * len(ratios))
    head = TwoMLPHead(cfg.width * 7 * 7, cfg.box_head_dim)
    from torchvision.models.detection.faster_rcnn import FastRCNNPredictor

    return FasterRCNN(
        backbone,
        num_classes=None,
        min_size=cfg.min_size_px,
        max_size=cfg.max_size_px,
        image_mean=[0.5],
        image_std=[0.25],
        rpn_anchor_generator=anchors,
        rpn_pre_nms_top_n_train=cfg.rpn_pre_nms_train,
        rpn_post_nms_top_n_train=cfg.rpn_post_nms_train,
        rpn_pre_nms_top_n_test=cfg.rpn_pre_nms_test,
        rpn_post_nms_top_n_test=cfg.rpn_post_nms_test,
        rpn_batch_size_per_image=cfg.rpn_batch,
        box_roi_pool=roi,
        box_head=head,
        box_predictor=FastRCNNPredictor(cfg.box_head_dim, 2),
        box_batch_size_per_image=cfg.roi_batch,
        box_detections_per_img=cfg.detections_per_img,
        box_score_thresh=cfg.score_thresh,
        **extra,
    )


class FixedAnchorGenerator(AnchorGenerator):
    """torchvision's AnchorGenerator, remembering its anchors in eval mode:
    every 640x480 frame has the same feature-map shapes, hence the same
    anchors, which torchvision rebuilds on every call (about 0.7 ms here)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._memo: tuple | None = None

    def forward(self, image_list, feature_maps):
        if self.training:
            return super().forward(image_list, feature_maps)
        key = (tuple(image_list.tensors.shape), tuple(tuple(f.shape[-2:]) for f in feature_maps),
               tuple(tuple(s) for s in image_list.image_sizes), image_list.tensors.dtype,
               torch.is_inference_mode_enabled())  # inference tensors may not enter autograd
        if self._memo is None or self._memo[0] != key:
            self._memo = (key, super().forward(image_list, feature_maps))
        return self._memo[1]


def fuse_batchnorm(model: nn.Module) -> nn.Module:
    """Fold every conv-then-BatchNorm pair into one biased conv, in place, for
    inference only (the running statistics become part of the weights, so
    the model can no longer be trained). Outputs agree to about 1e-5."""
    model.eval()
    for module in model.modules():
        if not isinstance(module, nn.Sequential):
            continue
        for i in range(len(module) - 1):
            conv, bn = module[i], module[i + 1]
            if not (isinstance(conv, nn.Conv2d) and isinstance(bn, nn.BatchNorm2d)):
                continue
            with torch.no_grad():
                scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
                fused = nn.Conv2d(conv.in_channels, conv.out_channels, conv.kernel_size, conv.stride, conv.padding,
                                  conv.dilation, conv.groups, bias=True)
                fused.weight.copy_(conv.weight * scale.reshape(-1, 1, 1, 1))
                bias = conv.bias if conv.bias is not None else torch.zeros_like(bn.running_mean)
                fused.bias.copy_((bias - bn.running_mean) * scale + bn.bias)
            module[i], module[i + 1] = fused, nn.Identity()
    return model


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
