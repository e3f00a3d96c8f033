"""Command-line overrides (``key=value``, ``+key=value``, ``~key``, ``group=option``, sweeps)
read by Hydra's own public parser, so every reader agrees with what Hydra ran.

Example:
    >>> keys(["+model.dropout=0.2", "features=box", "~trainer.max_time", "seed=1,2"])
    ['model.dropout', 'features', 'trainer.max_time', 'seed']
"""

from __future__ import annotations


def parse(overrides):
    """One Hydra ``Override`` per override string, in order."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    return OverridesParser.create().parse_overrides(list(overrides))


def keys(overrides) -> list[str]:
    """The key (or config group) each override sets, without its ``+``/``++``/``~`` prefix."""
    return [o.key_or_group for o in parse(overrides)]
