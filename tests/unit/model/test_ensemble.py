"""Merged nets against the reference: the mean of the members' calibrated logits, step by step too."""

from __future__ import annotations

import pytest
import torch

from pedstate.model import MotionStateNet
from pedstate.model.ensemble import merge

DIMS = {"position": 6, "angle": 4, "scale": 3}


def trained_members(k: int, **cfg) -> list[MotionStateNet]:
    """k nets with different weights, BatchNorm statistics and temperatures, in eval mode."""
    nets = []
    for m in range(k):
        torch.manual_seed(m)
        net = MotionStateNet(DIMS, hidden_size=8, embed_dim=3, **cfg).train()
        net({g: torch.randn(4, 9, d) * (m + 1) for g, d in DIMS.items()}, torch.ones(4, 9, dtype=torch.bool))
        net.temperature.fill_(0.5 + m)
        nets.append(net.eval())
    return nets


@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("rnn, layers", [("gru", 1), ("gru", 2), ("lstm", 1), ("lstm", 2)])
def test_merged_logits_are_the_members_mean(k, rnn, layers):
    nets = trained_members(k, rnn=rnn, num_layers=layers)
    merged = merge(nets)
    assert merged.config.hidden_size == 8 * k and merged.config.embed_dim == 3 * k
    torch.manual_seed(10)
    x = {g: torch.randn(3, 12, d) for g, d in DIMS.items()}
    mask = torch.ones(3, 12, dtype=torch.bool)
    mask[1, 7:] = False
    reference = torch.stack([n(x, mask)[0] for n in nets]).mean(0)
    got, _ = merged(x, mask)
    torch.testing.assert_close(got[mask], reference[mask], atol=1e-5, rtol=0)
    # online, one frame at a time with the carried state
    state, steps = None, []
    for t in range(12):
        logits, state = merged.step({g: v[:, t] for g, v in x.items()}, state)
        steps.append(logits)
    torch.testing.assert_close(torch.stack(steps, 1)[mask], reference[mask], atol=1e-5, rtol=0)


def test_members_of_different_recipes_are_refused():
    a = MotionStateNet(DIMS, hidden_size=8)
    b = MotionStateNet(DIMS, hidden_size=16)
    with pytest.raises(ValueError, match="network 1 is configured"):
        merge([a, b])
    with pytest.raises(ValueError, match="at least one"):
        merge([])


def test_checkpoints_of_different_recipes_are_an_error_naming_the_file(tmp_path):
    from pedstate.errors import InputError
    from pedstate.features import FeatureConfig
    from pedstate.features.groups import group_dims
    from pedstate.model.ensemble import merge_checkpoints

    features = FeatureConfig(groups=["position", "angle"])
    paths = []
    for name, hidden in (("a", 8), ("b", 16)):
        net = MotionStateNet(group_dims(features), hidden_size=hidden)
        paths.append(tmp_path / f"{name}.ckpt")
        torch.save({"state_dict": {"net." + k: v for k, v in net.state_dict().items()},
                    "hyper_parameters": {"net": net.hparams(), "features": features.__dict__}}, paths[-1])
    with pytest.raises(InputError, match=r"b\.ckpt: members: network configured .*hidden_size"):
        merge_checkpoints(paths, tmp_path / "merged.ckpt")
    assert not (tmp_path / "merged.ckpt").exists()
