"""Stand-ins for networks exported straight from other projects' code, to check that such exports run through
``parse3d layout --model it.onnx --contract ...`` with flags alone.

Both are our own small PyTorch modules with the *I/O* of the originals, exported the way those projects'
``torch.onnx.export`` calls would (no parse3d metadata):

- HorizonNet-like: input named ``input`` ``[1, 3, 512, 1024]``, two outputs left unnamed (PyTorch then names
  them by graph node number, e.g. ``'1087'``): ``[1, 2, 1024]`` boundary radians and ``[1, 1, 1024]`` corner
  logits. Run with ``--contract layout-1d`` (outputs bound by shape).
- LayoutNet-like: input ``[1, 6, 512, 1024]`` (RGB + line map), outputs edges ``[1, 3, 512, 1024]`` and corners
  ``[1, 1, 512, 1024]`` after a sigmoid (probabilities). Run with ``--contract layout-2d --probabilities``.

``python -m parse3d_train.standin OUT_DIR`` writes ``horizonnet_standin.onnx`` and ``layoutnet_standin.onnx``.
The weights are random: the check is about I/O, contracts and the pipeline, not accuracy.
"""

from __future__ import annotations

import os
import sys


def build_horizonnet_like():
    """A module with HorizonNet's I/O: image -> (bon [1, 2, W], cor [1, 1, W])."""
    import torch
    from torch import nn

    class HorizonNetLike(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.enc = nn.Sequential(
                nn.Conv2d(3, 16, 3, stride=2, padding=1), nn.ReLU(),
                nn.Conv2d(16, 32, 3, stride=2, padding=1), nn.ReLU(),
            )
            self.rnn = nn.LSTM(32, 32, batch_first=True, bidirectional=True)
            self.head = nn.Linear(64, 3 * 4)

        def forward(self, x):
            f = self.enc(x).mean(dim=2).permute(0, 2, 1)  # [B, 256, 32]
            f, _ = self.rnn(f)
            out = self.head(f)  # [B, 256, 12]
            b = out.shape[0]
            out = out.view(b, 256, 3, 4).permute(0, 2, 1, 3).reshape(b, 3, 1024)
            bon = torch.stack([-0.3 - 0.4 * torch.sigmoid(out[:, 0]), 0.3 + 0.4 * torch.sigmoid(out[:, 1])], dim=1)
            return bon, out[:, 2:3]

    return HorizonNetLike()


def build_layoutnet_like():
    """A module with LayoutNet's panorama I/O: RGB + line map -> (edges [1, 3, H, W], corners [1, 1, H, W])."""
    import torch
    from torch import nn

    class LayoutNetLike(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.net = nn.Sequential(
                nn.Conv2d(6, 16, 3, padding=1), nn.ReLU(), nn.Conv2d(16, 4, 3, padding=1),
            )

        def forward(self, x):
            y = torch.sigmoid(self.net(x))
            return y[:, :3], y[:, 3:]

    return LayoutNetLike()


def export_all(out_dir: str):
    """Exports both stand-ins (as foreign code would: no metadata, default output names)."""
    import torch

    os.makedirs(out_dir, exist_ok=True)
    torch.manual_seed(0)
    paths = []
    for name, module, shape, in_name in [
        ("horizonnet_standin.onnx", build_horizonnet_like(), (1, 3, 512, 1024), "input"),
        ("layoutnet_standin.onnx", build_layoutnet_like(), (1, 6, 512, 1024), "x"),
    ]:
        module.eval()
        path = os.path.join(out_dir, name)
        torch.onnx.export(module, (torch.rand(*shape),), path, input_names=[in_name], opset_version=17, dynamo=False)
        paths.append(path)
    return paths


def main(argv=None) -> None:
    """``python -m parse3d_train.standin OUT_DIR``."""
    args = list(sys.argv[1:] if argv is None else argv)
    for p in export_all(args[0] if args else "standins"):
        print(p)


if __name__ == "__main__":
    main()
