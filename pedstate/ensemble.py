"""Merge runs into one model: ``python -m pedstate.ensemble 'members=[a.ckpt,b.ckpt,c.ckpt]' output=...``.

The checkpoints must come from one recipe (same features and network sizes; different seeds).
The output is one checkpoint of a k-times wider network whose logits are the mean of the
members' calibrated logits (``pedstate.model.ensemble``), so predict, evaluate, calibrate,
export and the online estimator take it as they take any checkpoint. Calibrate it again
(``python -m pedstate.calibrate``) to fit the mean's own temperature.
"""

from __future__ import annotations

import logging

from omegaconf import ListConfig

from pedstate.cli import command
from pedstate.errors import InputError

log = logging.getLogger(__name__)


@command("ensemble")
def main(cfg) -> None:
    from pedstate.model.ensemble import merge_checkpoints

    members = cfg.members
    if isinstance(members, str) or not isinstance(members, ListConfig) or len(members) < 2:
        raise InputError("command line", "members", f"needs a list of two or more checkpoints, got {members!r}",
                         "pass 'members=[<run 1>/checkpoints/<best>.ckpt,<run 2>/checkpoints/<best>.ckpt]'")
    hp = merge_checkpoints(list(members), cfg.output)
    log.info("wrote %s: %d members, GRU width %d (%s)", cfg.output, len(members), hp["net"]["hidden_size"],
             ", ".join(f"T={m['temperature']:.3f}" for m in hp["ensemble"]))


if __name__ == "__main__":
    main()
