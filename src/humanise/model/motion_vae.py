"""The cVAE's motion half (paper section 4.2): a bi-GRU encoder to (mu, log-var) and a
transformer decoder queried by one time code per frame against [z; condition tokens].

Each frame's query encodes both its index t and its phase t / (n - 1), so one model
generates any length: the phase tells the decoder where the clip ends. With
``clip_lengths`` (``MotionConfig.length_codes``) n is each clip's own length and a batch's
padding is masked out of the decoder's self-attention, as at generation, where every row is
as long as asked; without, n is the padded batch length (models trained before
2026-12-25), so in training the phase of a short clip never reached 1 and a generated clip
did not know where it ends.
"""

from __future__ import annotations

import math

import torch
from jaxtyping import Bool, Float
from torch import Tensor, nn


class MotionEncoder(nn.Module):
    def __init__(self, motion_dim: int, condition_width: int, hidden: int, latent: int) -> None:
        super().__init__()
        self.input = nn.Linear(motion_dim + condition_width, hidden)
        self.gru = nn.GRU(hidden, hidden, batch_first=True, bidirectional=True)
        self.out = nn.Linear(2 * hidden, 2 * latent)

    def forward(self, motion: Float[Tensor, "B T D"], mask: Bool[Tensor, "B T"],
                condition: Float[Tensor, "B C"]) -> tuple[Tensor, Tensor]:
        frames = motion.shape[1]
        x = self.input(torch.cat([motion, condition[:, None].expand(-1, frames, -1)], -1))
        lengths = mask.sum(1).cpu()
        packed = nn.utils.rnn.pack_padded_sequence(x, lengths, batch_first=True,
                                                   enforce_sorted=False)
        _, hidden = self.gru(packed)  # [2, B, H]: the last state of each direction
        mu, log_var = self.out(torch.cat([hidden[0], hidden[1]], -1)).chunk(2, dim=-1)
        return mu, log_var


def time_codes(frames: int, width: int, device: torch.device | str = "cpu",
               lengths: Tensor | None = None) -> Float[Tensor, "B T W"]:
    """Sinusoids of the frame index (first half of the channels) and of the phase
    t / (n - 1) (second half): n is ``frames`` for every row (B = 1), or each row's own
    length in ``lengths`` (padded frames get phase 1)."""
    half = width // 2
    t = torch.arange(frames, dtype=torch.float32, device=device)
    if lengths is None:
        phase = (t / max(frames - 1, 1))[None]
    else:
        span = (lengths.to(device=device, dtype=torch.float32) - 1).clamp(min=1)
        phase = (t[None] / span[:, None]).clamp(max=1.0)
    t = t[None].expand(len(phase), -1)

    def sinusoids(x: Tensor, channels: int, scale: float) -> Tensor:
        freqs = torch.exp(-math.log(scale) * torch.arange(0, channels, 2, device=device)
                          / channels)
        angles = x[..., None] * freqs
        return torch.cat([angles.sin(), angles.cos()], -1)[..., :channels]

    return torch.cat([sinusoids(t, half, 1000.0), sinusoids(phase * math.pi, width - half,
                                                             100.0)], -1)


class MotionDecoder(nn.Module):
    def __init__(self, motion_dim: int, width: int, heads: int, layers: int, ff: int,
                 dropout: float) -> None:
        super().__init__()
        self.width = width
        self.query = nn.Linear(width, width)
        layer = nn.TransformerDecoderLayer(width, heads, ff, dropout, batch_first=True,
                                           activation="gelu")
        self.decoder = nn.TransformerDecoder(layer, layers)
        self.out = nn.Linear(width, motion_dim)

    def forward(self, memory: Float[Tensor, "B M W"], frames: int,
                clip_lengths: Tensor | None = None) -> Float[Tensor, "B T D"]:
        """``frames`` per row; ``clip_lengths`` (``[B]``, at most ``frames``): each row's
        own length, the rest padding that no real frame attends to."""
        queries = self.query(time_codes(frames, self.width, memory.device, clip_lengths))
        queries = queries.expand(memory.shape[0], -1, -1)
        padding = None
        if clip_lengths is not None:
            steps = torch.arange(frames, device=memory.device)
            padding = steps[None] >= clip_lengths.to(memory.device)[:, None]
        return self.out(self.decoder(queries, memory, tgt_key_padding_mask=padding))
