"""The paper's detector architecture, sized for a CPU: torchvision's
FasterRCNN (region proposal network with anchors, RoI Align, a two-layer box
head, NMS) on a small single-feature-map backbone.

Input: a batch of (1, H, W) float tensors in [0, 1], the CLAHE grayscale image
(harness.perception.preprocess). The internal transform normalises with one
mean/std and never rescales a 640x480 image (min_size = 480, max_size = 640).
Output boxes are (x0, y0, x1, y1) in input pixels; class 1 is "pad".
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn
from torchvision.models.detection import FasterRCNN
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.faster_rcnn import TwoMLPHead
from torchvision.ops import MultiScaleRoIAlign

from harness.config import spec_field


@dataclass(frozen=True)
class ModelConfig:
    """Architecture of the detector; saved with every checkpoint.

    width: channels of the backbone's last stage (the feature map), stride 16.
    anchor_sizes_px: anchor side lengths (sqrt of area), pixels at input scale.
    anchor_ratios: anchor height/width ratios.
    dilations: dilation of each stride-16 block after the last downsampling.
    """

    width: int = spec_field(64, lo=8, hi=512)
    dilations: tuple[int, ...] = (2, 4, 8)
    anchor_sizes_px: tuple[int, ...] = (24, 48, 96, 192, 384)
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
    """Grayscale (1 channel) to one stride-16 feature map of ``width`` channels."""

    def __init__(self, width: int = 64, dilations: tuple[int, ...] = (2, 4, 8)):
        super().__init__()
        w = width
        # dilated blocks at stride 16 widen the receptive field to about the
        # whole image, so a pad filling the frame (1 m up) is still seen whole
        tail = [_dw_block(w, w, 1, d) for d in dilations]
        self.body = nn.Sequential(
            _conv_bn(1, 16, 2),  # /2
            _dw_block(16, 24, 2),  # /4
            _dw_block(24, 32, 1),
            _dw_block(32, 48, 2),  # /8
            _dw_block(48, 48, 1),
            _dw_block(48, w, 2),  # /16
            *tail,
        )
        self.out_channels = w

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x)


def build_model(cfg: ModelConfig | None = None) -> FasterRCNN:
    """A freshly initialised detector (no pretrained weights exist here)."""
    cfg = cfg or ModelConfig()
    backbone = SmallBackbone(cfg.width, tuple(cfg.dilations))
    anchors = AnchorGenerator(sizes=(tuple(cfg.anchor_sizes_px),), aspect_ratios=(tuple(cfg.anchor_ratios),))
    roi = MultiScaleRoIAlign(featmap_names=["0"], output_size=7, sampling_ratio=2)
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
    )


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
