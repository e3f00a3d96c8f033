"""The motion-state network (paper II-C): group embeddings -> dropout -> GRU/LSTM -> logits.

One set of weights serves two paths: ``forward`` over padded batches (training, batch
evaluation) and ``step`` one frame at a time with a carried state (online). In eval mode
both give the same probabilities.

The logits are divided by ``temperature``, a scalar buffer (1.0: none) fitted after training on
the validation frames (``pedstate.metrics.calibration.fit_temperature``): it is part of the
state_dict, so every path that loads or traces the net applies it. Dividing both logits by one
positive number keeps their order: the decision at P(walking) = 0.5 does not move.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

from pedstate.errors import InputError
from pedstate.model.embedding import GroupEmbedding

State = torch.Tensor | tuple[torch.Tensor, torch.Tensor]


@dataclass
class NetConfig:
    group_dims: dict[str, int]
    embed_dim: int = 16
    hidden_size: int = 64
    num_layers: int = 1
    rnn: str = "gru"  # "gru" | "lstm"; unidirectional, since it runs online
    dropout: float = 0.5
    num_classes: int = 2  # 0 standing, 1 walking

    def __post_init__(self):
        # Overrides arrive as whatever the command line said: name the key and the fix.
        for key in ("embed_dim", "hidden_size", "num_layers"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InputError("config", "model", f"model.{key} must be a positive integer, got {value!r}",
                                 f"e.g. model.{key}=2")
        if isinstance(self.dropout, bool) or not isinstance(self.dropout, (int, float)) or not 0 <= self.dropout < 1:
            raise InputError("config", "model", f"model.dropout must be a number in [0, 1), got {self.dropout!r}",
                             "e.g. model.dropout=0.2")
        if self.rnn not in ("gru", "lstm"):
            raise InputError("config", "model", f"model.rnn must be 'gru' or 'lstm', got {self.rnn!r}",
                             "pass model=gru or model=lstm")


class MotionStateNet(nn.Module):
    """Example:
        >>> net = MotionStateNet({"position": 20, "box": 5}).eval()
        >>> feats = {"position": torch.randn(3, 10, 20), "box": torch.randn(3, 10, 5)}
        >>> logits, state = net(feats, torch.ones(3, 10, dtype=torch.bool))
        >>> logits.shape, state.shape
        (torch.Size([3, 10, 2]), torch.Size([1, 3, 64]))
    """

    def __init__(self, group_dims: dict[str, int], **kwargs):
        super().__init__()
        self.config = cfg = NetConfig(dict(group_dims), **kwargs)
        self.embed = nn.ModuleDict({g: GroupEmbedding(d, cfg.embed_dim) for g, d in cfg.group_dims.items()})
        self.dropout = nn.Dropout(cfg.dropout)
        rnn = nn.GRU if cfg.rnn == "gru" else nn.LSTM
        self.rnn = rnn(cfg.embed_dim * len(cfg.group_dims), cfg.hidden_size, cfg.num_layers, batch_first=True)
        self.head = nn.Linear(cfg.hidden_size, cfg.num_classes)
        self.register_buffer("temperature", torch.tensor(1.0))

    def logits(self, hidden: torch.Tensor) -> torch.Tensor:
        """The head on the RNN's outputs, calibrated: ``head(hidden) / temperature``."""
        return self.head(hidden) / self.temperature

    def forward(self, features: dict[str, torch.Tensor], mask: torch.Tensor,
                state: State | None = None) -> tuple[torch.Tensor, State]:
        """features {g: (B, T, d)}, mask (B, T) of real steps -> logits (B, T, C), state.

        Padding sits at the end of each row, so a unidirectional RNN's outputs at real steps
        never see it; no packing needed.
        """
        missing = set(self.embed) - set(features)
        if missing:
            raise KeyError(f"features lack groups {sorted(missing)} this model was trained with")
        x = torch.cat([self.embed[g](features[g], mask) for g in self.embed], dim=-1)
        out, state = self.rnn(self.dropout(x), state)
        return self.logits(out), state

    @torch.no_grad()
    def step(self, features: dict[str, torch.Tensor], state: State | None = None) -> tuple[torch.Tensor, State]:
        """One frame for B pedestrians: features {g: (B, d)} -> logits (B, C), new state."""
        B = next(iter(features.values())).shape[0]
        mask = torch.ones(B, 1, dtype=torch.bool, device=self.head.weight.device)
        logits, state = self.forward({g: x[:, None] for g, x in features.items()}, mask, state)
        return logits[:, 0], state

    def hparams(self) -> dict:
        return asdict(self.config)
