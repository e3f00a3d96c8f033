"""The network: padding never reaches BatchNorm, and batch == step-by-step."""

from __future__ import annotations

import pytest
import torch

from pedstate.model import MotionStateNet
from pedstate.model.embedding import GroupEmbedding

DIMS = {"position": 20, "distance": 24, "angle": 32, "angle_dynamic": 16}


def test_batchnorm_statistics_ignore_padding():
    torch.manual_seed(0)
    emb = GroupEmbedding(4, 8).train()
    x = torch.randn(3, 10, 4)
    mask = torch.zeros(3, 10, dtype=torch.bool)
    mask[0, :10], mask[1, :6], mask[2, :3] = True, True, True
    padded = x.clone()
    padded[~mask] = 1e6  # garbage in the padding
    ref = GroupEmbedding(4, 8).train()
    ref.load_state_dict(emb.state_dict())
    out = emb(padded, mask)
    ref_out = torch.tanh(ref.norm(ref.linear(x[mask])))  # BatchNorm over real steps alone
    torch.testing.assert_close(out[mask], ref_out)
    torch.testing.assert_close(emb.norm.running_mean, ref.norm.running_mean)
    torch.testing.assert_close(emb.norm.running_var, ref.norm.running_var)
    assert (out[~mask] == 0).all()


@pytest.mark.parametrize("rnn,layers", [("gru", 1), ("lstm", 1), ("gru", 2)])
def test_batch_forward_equals_step_by_step(rnn, layers):
    torch.manual_seed(1)
    net = MotionStateNet(DIMS, rnn=rnn, num_layers=layers)
    net.train()
    for _ in range(3):  # move BatchNorm running statistics away from their init
        net({g: torch.randn(4, 12, d) for g, d in DIMS.items()}, torch.ones(4, 12, dtype=torch.bool))
    net.eval()
    lengths = [17, 9, 1]
    feats = {g: torch.randn(3, 17, d) for g, d in DIMS.items()}
    mask = torch.arange(17)[None] < torch.tensor(lengths)[:, None]
    batch_probs = net(feats, mask)[0].softmax(-1)
    for b, n in enumerate(lengths):
        state = None
        for t in range(n):
            logits, state = net.step({g: x[b : b + 1, t] for g, x in feats.items()}, state)
            torch.testing.assert_close(logits.softmax(-1)[0], batch_probs[b, t], atol=1e-5, rtol=0)


def test_unknown_rnn_is_rejected():
    with pytest.raises(ValueError, match="model.rnn"):
        MotionStateNet(DIMS, rnn="transformer")


def test_missing_group_names_it():
    net = MotionStateNet({"position": 20, "box": 5}).eval()
    with pytest.raises(KeyError, match="box"):
        net({"position": torch.zeros(1, 2, 20)}, torch.ones(1, 2, dtype=torch.bool))
