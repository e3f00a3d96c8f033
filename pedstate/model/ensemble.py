"""Several trained nets as one: the mean of their logits, exactly, in a single wider MotionStateNet.

Seeds of one recipe differ most where the data says least (a perturbation, a new camera): one
seed drops 0.04 under doubled jitter from behind, the next 0.13. Their mean is steadier than any
one of them, and since k nets side by side are one net of k times the width with block-diagonal
weights, the merged net runs on every backend and export as it is: nothing downstream knows.

Member m's channels sit at ``m * width`` inside every group's embedding, every gate of every
RNN layer and the hidden state; the cross-member blocks are zero, so no member reads another.
The head divides each member's logits by its own temperature and by k, so the merged net's
logits are the mean of the members' calibrated logits and its own temperature starts at 1.

Example:
    >>> import torch
    >>> nets = [MotionStateNet({"position": 4}, hidden_size=8, embed_dim=3).eval() for _ in range(3)]
    >>> merged = merge(nets)
    >>> x, mask = {"position": torch.randn(2, 5, 4)}, torch.ones(2, 5, dtype=torch.bool)
    >>> mean = torch.stack([n(x, mask)[0] for n in nets]).mean(0)
    >>> torch.allclose(merged(x, mask)[0], mean, atol=1e-5)
    True
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import torch

from pedstate.errors import InputError
from pedstate.model.net import MotionStateNet


def merge(nets: list[MotionStateNet]) -> MotionStateNet:
    """One net whose logits are the mean of ``nets``' logits (same groups, sizes and RNN)."""
    if not nets:
        raise ValueError("merge needs at least one network")
    cfg = asdict(nets[0].config)
    for i, net in enumerate(nets[1:], 1):
        if asdict(net.config) != cfg:
            raise ValueError(f"network {i} is configured {asdict(net.config)}, network 0 {cfg}: "
                             "only nets of one recipe (different seeds) can be merged")
    k, e, h = len(nets), cfg["embed_dim"], cfg["hidden_size"]
    merged = MotionStateNet(cfg.pop("group_dims"), **{**cfg, "embed_dim": k * e, "hidden_size": k * h}).eval()
    with torch.no_grad():
        for g, emb in merged.embed.items():
            target = emb.state_dict(keep_vars=True)
            for name in ("linear.weight", "linear.bias", "norm.weight", "norm.bias", "norm.running_mean",
                         "norm.running_var"):
                target[name].copy_(torch.cat([n.embed[g].state_dict()[name] for n in nets]))
        gates = 3 if cfg["rnn"] == "gru" else 4
        groups = list(merged.embed)
        for layer in range(cfg["num_layers"]):
            w_ih, w_hh = (getattr(merged.rnn, f"{w}_l{layer}") for w in ("weight_ih", "weight_hh"))
            w_ih.zero_()
            w_hh.zero_()
            for m, net in enumerate(nets):
                src_ih, src_hh = (getattr(net.rnn, f"{w}_l{layer}") for w in ("weight_ih", "weight_hh"))
                # inputs: the embeddings (group-major, member-minor) at layer 0, the hidden state above
                cols = ([(gi * k * e + m * e, gi * e, e) for gi in range(len(groups))] if layer == 0
                        else [(m * h, 0, h)])
                for gate in range(gates):
                    rows, src_rows = slice(gate * k * h + m * h, gate * k * h + (m + 1) * h), slice(gate * h, (gate + 1) * h)
                    for dst, src, width in cols:
                        w_ih[rows, dst:dst + width] = src_ih[src_rows, src:src + width]
                    w_hh[rows, m * h:(m + 1) * h] = src_hh[src_rows]
            for b in ("bias_ih", "bias_hh"):
                target = getattr(merged.rnn, f"{b}_l{layer}")
                parts = [getattr(n.rnn, f"{b}_l{layer}").view(gates, h) for n in nets]
                target.copy_(torch.stack(parts, 1).reshape(-1))  # (gate, member, h) as the rows above
        scale = [1.0 / (k * float(n.temperature)) for n in nets]
        merged.head.weight.copy_(torch.cat([n.head.weight * s for n, s in zip(nets, scale)], dim=1))
        merged.head.bias.copy_(sum(n.head.bias * s for n, s in zip(nets, scale)))
        merged.temperature.fill_(1.0)
    return merged


def merge_checkpoints(paths: list, output, labels: list[str] | None = None) -> dict:
    """Write the merge of the checkpoints at ``paths`` to ``output`` (written whole or not at all);
    returns its hyper_parameters: the first member's, with the merged net and ``ensemble``
    (each member's label, by default its checkpoint's path, and temperature)."""
    from pedstate.atomic import replacing
    from pedstate.model.checkpoint import load_checkpoint

    if not paths:
        raise InputError("command line", "members", "empty", "name two or more checkpoints of one recipe")
    members = [load_checkpoint(p) for p in paths]
    nets = [net for net, _, _ in members]
    one_recipe = "merge runs of one recipe that differ by seed"
    for p, (net, features, _) in zip(paths[1:], members[1:]):
        if features != members[0][1]:
            raise InputError(p, "members", f"features {features} differ from {paths[0]}'s {members[0][1]}", one_recipe)
        if asdict(net.config) != asdict(nets[0].config):
            raise InputError(p, "members", f"network configured {asdict(net.config)}, {paths[0]}'s "
                             f"{asdict(nets[0].config)}", one_recipe)
    net = merge(nets)
    hp = dict(members[0][2])
    hp["net"] = net.hparams()
    labels = labels or [str(Path(p).resolve()) for p in paths]
    hp["ensemble"] = [{"member": name, "temperature": float(n.temperature)} for name, n in zip(labels, nets)]
    with replacing(Path(output)) as (tmp,):
        torch.save({"state_dict": {"net." + k: v for k, v in net.state_dict().items()}, "hyper_parameters": hp}, tmp)
    return hp
