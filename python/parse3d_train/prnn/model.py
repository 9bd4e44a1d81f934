"""The 3D-PRNN networks: the depth encoder and the step model (a 3-layer LSTM with a mixture-density head).

I/O follows the ``prnn-encoder`` and ``prnn-step`` contracts of MODELS.md. The step model sees, at step t, the
previous step's 6 values, the one-hot of the axis step t predicts (x, y, z repeating) and the 32-d depth feature.
"""

from __future__ import annotations

import torch
from torch import nn

FEATURE = 32
COMPONENTS = 20
LAYERS = 3
PREV = 9  # 6 values of the previous step + one-hot of this step's axis


class Encoder(nn.Module):
    """``depth [1, 1, 64, 64]`` -> ``feature [1, 32]``."""

    def __init__(self) -> None:
        super().__init__()
        ch = [1, 16, 32, 64, 64]
        layers = []
        for a, b in zip(ch, ch[1:]):
            layers += [nn.Conv2d(a, b, 3, stride=2, padding=1), nn.ReLU()]
        self.conv = nn.Sequential(*layers)
        self.fc = nn.Linear(64 * 4 * 4, FEATURE)

    def forward(self, depth: torch.Tensor) -> torch.Tensor:
        # Linear output: a tanh here saturated and collapsed every feature to the same corner of the cube.
        return self.fc(self.conv(depth).flatten(1))


class StepModel(nn.Module):
    """The LSTM and its heads; :meth:`sequence` runs it over a whole sequence, :meth:`forward` one step."""

    def __init__(self, hidden: int) -> None:
        super().__init__()
        self.hidden = hidden
        self.lstm = nn.LSTM(PREV + FEATURE, hidden, num_layers=LAYERS, batch_first=True)
        self.mdn = nn.Linear(hidden, COMPONENTS * 6)
        self.flags = nn.Linear(hidden, 4)  # stop, rotation axis, rotation value, symmetry

    def heads(self, out: torch.Tensor):
        """MDN parameters and flags from LSTM outputs ``[..., hidden]`` (raw stop/axis/symmetry logits)."""
        m = self.mdn(out)
        k = COMPONENTS
        pi_logits = m[..., :k]
        mu = m[..., k:3 * k].reshape(*m.shape[:-1], k, 2)
        log_sigma = m[..., 3 * k:5 * k].reshape(*m.shape[:-1], k, 2).clamp(-7.0, 5.0)
        rho = torch.tanh(m[..., 5 * k:]) * 0.999
        f = self.flags(out)
        return pi_logits, mu, log_sigma, rho, f

    def sequence(self, prev: torch.Tensor, feature: torch.Tensor):
        """Teacher-forced run: ``prev [B, T, 9]``, ``feature [B, 32]``."""
        x = torch.cat([prev, feature[:, None, :].expand(-1, prev.shape[1], -1)], -1)
        out, _ = self.lstm(x)
        return self.heads(out)

    def forward(self, prev, feature, h, c):
        """One step, as exported: probabilities and positive sigmas, the new state."""
        x = torch.cat([prev, feature], -1)[:, None, :]
        out, (h2, c2) = self.lstm(x, (h, c))
        pi_logits, mu, log_sigma, rho, f = self.heads(out[:, 0])
        return (torch.softmax(pi_logits, -1), mu, torch.exp(log_sigma), rho, torch.sigmoid(f[:, 0:1]),
                torch.sigmoid(f[:, 1:2]), f[:, 2:3], torch.sigmoid(f[:, 3:4]), h2, c2)


STEP_INPUTS = ["prev", "feature", "h", "c"]
STEP_OUTPUTS = ["pi", "mu", "sigma", "rho", "stop", "rotation_axis", "rotation", "symmetry", "h_out", "c_out"]
