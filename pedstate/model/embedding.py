"""Per-group embedding: Linear -> BatchNorm over real steps only -> tanh."""

from __future__ import annotations

import torch
from torch import nn


class GroupEmbedding(nn.Module):
    """Embeds one feature group; padded steps neither feed BatchNorm statistics nor get output.

    Example:
        >>> emb = GroupEmbedding(5, 16)
        >>> x, mask = torch.randn(2, 7, 5), torch.ones(2, 7, dtype=torch.bool)
        >>> emb(x, mask).shape
        torch.Size([2, 7, 16])
    """

    def __init__(self, in_dim: int, out_dim: int):
        super().__init__()
        self.linear = nn.Linear(in_dim, out_dim)
        # A plain BatchNorm1d on the gathered real steps: statistics see no padding, and
        # convert_sync_batchnorm can still swap it for SyncBatchNorm under DDP.
        self.norm = nn.BatchNorm1d(out_dim)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        out = x.new_zeros(*x.shape[:-1], self.linear.out_features)
        out[mask] = torch.tanh(self.norm(self.linear(x[mask])))
        return out
