"""A compact HorizonNet-style 1D layout network (PyTorch).

Model card
----------
Input: ``[B, 3, 512, 1024]`` RGB in [0, 1] of an aligned equirectangular panorama. Outputs (contract
``layout-1d``, MODELS.md): ``boundary`` ``[B, 2, 1024]`` (ceiling then floor boundary, radians, positive
downward as HorizonNet's ``bon``) and ``corner`` ``[B, 1, 1024]`` (wall-wall corner logits).

Architecture: the panorama is first area-averaged 4x (to 128 x 256, inside the graph, so the exported model keeps
the contract's 512 x 1024 input), then a ResNet-style encoder (stem + four stages of two basic residual blocks, strides 2, widths 32-256),
features of every stage compressed in height (strided convolutions, then averaged over the remaining rows) and
concatenated into one 1D sequence at a quarter of the panorama width; a bidirectional LSTM over that sequence with
circular padding; a linear head emitting 3 values per column for 4 columns per step (256 steps x 4 = 1024).

Why this design: HorizonNet showed that room layout is well described by three values per image column, and that
a recurrent layer over columns gives the global context needed for occluded corners; its ResNet-50 encoder,
however, is 5-10x more compute than the layout task needs on a CPU. This network keeps HorizonNet's 1D
representation (so its outputs can be post-processed by any HorizonNet-compatible fitter, parse3d's included),
its height compression and its BiLSTM, with a small ResNet encoder (4.0 M parameters, most of them in the last stage and the BiLSTM) so that CPU
inference stays in the tens of milliseconds. Horizontal circular padding makes the network respect the panorama's wrap.

Training data: parse3d's synthetic rooms (:mod:`parse3d_train.dataset`); expect a domain gap on real photos until
it is fine-tuned on real layout datasets (their licences are research-only).
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

WIDTH = 1024
HEIGHT = 512
STEP_COLS = 4
DOWNSAMPLE = 4


class CircularConv(nn.Module):
    """A 2D convolution with circular padding along the width and zero padding along the height."""

    def __init__(self, cin: int, cout: int, k: int = 3, stride: int = 1) -> None:
        super().__init__()
        self.pad = k // 2
        self.conv = nn.Conv2d(cin, cout, k, stride=stride, padding=0, bias=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        p = self.pad
        if p:
            x = torch.cat([x[..., -p:], x, x[..., :p]], dim=3)
            x = F.pad(x, (0, 0, p, p))
        return self.conv(x)


class BasicBlock(nn.Module):
    """A ResNet basic block with circular width padding."""

    def __init__(self, cin: int, cout: int, stride: int = 1) -> None:
        super().__init__()
        self.c1 = CircularConv(cin, cout, 3, stride)
        self.b1 = nn.BatchNorm2d(cout)
        self.c2 = CircularConv(cout, cout, 3, 1)
        self.b2 = nn.BatchNorm2d(cout)
        self.skip = (
            nn.Sequential(nn.Conv2d(cin, cout, 1, stride=stride, bias=False), nn.BatchNorm2d(cout))
            if stride != 1 or cin != cout
            else nn.Identity()
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = F.relu(self.b1(self.c1(x)))
        y = self.b2(self.c2(y))
        return F.relu(y + self.skip(x))


class HeightCompression(nn.Module):
    """Squeezes a feature map's height: strided convolutions, then the mean over the remaining rows, and resamples
    the width to the sequence length."""

    def __init__(self, cin: int, cout: int, steps: int) -> None:
        super().__init__()
        self.steps = steps
        self.net = nn.Sequential(
            CircularConv(cin, cout, 3, 1),
            nn.BatchNorm2d(cout),
            nn.ReLU(inplace=True),
            nn.Conv2d(cout, cout, (3, 1), stride=(2, 1), padding=(1, 0), bias=False),
            nn.BatchNorm2d(cout),
            nn.ReLU(inplace=True),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.net(x).mean(dim=2)
        if y.shape[-1] != self.steps:
            y = F.interpolate(y, size=self.steps, mode="linear", align_corners=False)
        return y


class CompactHorizonNet(nn.Module):
    """The network of the module docstring."""

    def __init__(self, widths=(32, 64, 128, 256), hidden: int = 128) -> None:
        super().__init__()
        steps = WIDTH // STEP_COLS
        self.stem = nn.Sequential(CircularConv(3, widths[0], 7, 2), nn.BatchNorm2d(widths[0]), nn.ReLU(inplace=True))
        stages, comps = [], []
        cin = widths[0]
        for i, w in enumerate(widths):
            stages.append(nn.Sequential(BasicBlock(cin, w, 1 if i == 0 else 2), BasicBlock(w, w)))
            comps.append(HeightCompression(w, w // 2, steps))
            cin = w
        self.stages = nn.ModuleList(stages)
        self.compress = nn.ModuleList(comps)
        feat = sum(w // 2 for w in widths)
        self.rnn = nn.LSTM(feat, hidden, num_layers=2, batch_first=True, bidirectional=True, dropout=0.2)
        self.head = nn.Linear(2 * hidden, 3 * STEP_COLS)
        # Start from a plausible room: ceiling at -0.5 rad, floor at +0.5 rad, few corners.
        with torch.no_grad():
            self.head.bias.copy_(torch.tensor([-0.5, 0.5, -3.0] * STEP_COLS))

    def forward(self, x: torch.Tensor):
        """``x`` ``[B, 3, 512, 1024]`` in [0, 1] -> ``(boundary [B, 2, 1024], corner logits [B, 1, 1024])``."""
        return self.forward_low(F.avg_pool2d(x, DOWNSAMPLE))

    def forward_low(self, x: torch.Tensor):
        """The network on an already area-downsampled panorama ``[B, 3, 128, 256]`` (what training feeds)."""
        mean = x.new_tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1)
        std = x.new_tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1)
        y = self.stem((x - mean) / std)
        feats = []
        for stage, comp in zip(self.stages, self.compress):
            y = stage(y)
            feats.append(comp(y))
        seq = torch.cat(feats, dim=1).permute(0, 2, 1)  # [B, steps, C]
        seq, _ = self.rnn(seq)
        out = self.head(seq)  # [B, steps, 3 * STEP_COLS]
        b, steps, _ = out.shape
        out = out.view(b, steps, 3, STEP_COLS).permute(0, 2, 1, 3).reshape(b, 3, steps * STEP_COLS)
        return out[:, :2], out[:, 2:3]


def parameter_count(model: nn.Module) -> int:
    """Number of trainable parameters."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)
