"""A run directory's ``config.yaml`` read back as data, never as code.

Evaluate (without ``data=``) and ``train resume=`` build objects from the config a training run
saved. That file may come from someone else (a colleague's run, a paper's release), and Hydra
calls whatever its ``_target_`` keys name. So before anything is built from it, the file is
resolved (interpolations first, so that what is checked is what is built) and every ``_target_``
at any depth, in dicts and lists alike, must be one that pedstate's own configs name
(``conf/**/*.yaml`` and ``sweeps/**/*.yaml``, shipped in the wheel as ``pedstate/conf`` and
``pedstate/sweeps``). A target is compared as a string, never imported or looked up. Anything
else is an ``InputError`` naming the file and the key.

The user's own command line and config directory are trusted as Hydra trusts them: only a file
read back from a run directory is checked here.

Example:
    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "config.yaml"
    >>> _ = path.write_text("data: {_target_: pedstate.data.SyntheticSource, num_videos: 4}")
    >>> trusted_run_config(path).data.num_videos
    4
    >>> _ = path.write_text("data: {_target_: builtins.exec, _args_: ['print(1)']}")
    >>> trusted_run_config(path, fix="pass data=... on the command line")
    Traceback (most recent call last):
    ...
    pedstate.errors.InputError: ...config.yaml: data._target_: builds builtins.exec, which ... (fix: pass data=...)
"""

from __future__ import annotations

import functools
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from pedstate import locations
from pedstate.errors import InputError

TARGET = "_target_"


@functools.cache
def allowed_targets() -> frozenset[str]:
    """Every ``_target_`` string that pedstate's own config and sweep files name."""
    found = set()
    for directory in (locations.config_dir(), locations.sweeps_dir()):
        for f in sorted(directory.rglob("*.yaml")):
            found |= {v for _, v, is_target in _leaves(OmegaConf.to_container(OmegaConf.load(f)), "") if is_target}
    return frozenset(t for t in found if isinstance(t, str) and "${" not in t)


def trusted_run_config(path: Path, fix: str = "", vouched: frozenset[str] = frozenset(),
                       here: dict[str, str] | None = None) -> DictConfig:
    """The run's config, resolved, with no interpolation left and no ``_target_`` outside
    ``allowed_targets()``; ``fix`` is what the error tells the user to do. ``vouched``: dotted
    ``_target_`` keys the user's own command line sets (``callbacks.x._target_``), not checked.
    ``here``: the directories of this machine and run for keys of the saved config
    (``{"paths.cache_dir": ...}``); every value at or under the saved directory is moved there,
    so that a run made elsewhere (another user, another machine) writes nowhere but here."""
    path = Path(path)
    try:
        raw = OmegaConf.load(path)
        container = OmegaConf.to_container(raw, resolve=True)
    except Exception as err:  # noqa: BLE001 (YAML and OmegaConf raise many types for a bad file)
        raise InputError(path, "config", f"cannot be read and resolved ({type(err).__name__}: "
                         f"{str(err).splitlines()[0] if str(err) else ''})", fix) from None
    if not isinstance(container, dict):
        raise InputError(path, "config", "not a mapping of config keys", fix)
    moves = {}
    for key, now in (here or {}).items():
        saved = OmegaConf.select(OmegaConf.create(container), key, default=None)
        if isinstance(saved, str) and saved.rstrip("/") and saved.rstrip("/") != str(now).rstrip("/"):
            moves[saved.rstrip("/")] = str(now).rstrip("/")
    container = moved(container, moves)
    for key, value, is_target in _leaves(container, ""):
        # "\\${x}" in the file resolves to the text "${x}", which would be resolved again when
        # built, after this check: refuse it.
        if isinstance(value, str) and "${" in value:
            raise InputError(path, key, f"{value!r} is an interpolation left after resolving (an escaped ${{...}})",
                             fix)
        if is_target and key not in vouched and (
                not isinstance(value, str) or value not in allowed_targets()):
            raise InputError(path, key, f"builds {value}, which pedstate's own configs never name: a run "
                             "directory's config may only build pedstate's own objects", fix)
    return OmegaConf.create(container)


def _leaves(node, prefix: str, is_target: bool = False):
    """(dotted key, value, whether it is a ``_target_``) of every ``_target_`` and every other
    value that is no dict or list, at any depth: ``a.b._target_``, ``a._args_[0]._target_``."""
    if isinstance(node, dict) and not is_target:
        for key, value in node.items():
            yield from _leaves(value, f"{prefix}.{key}" if prefix else str(key), key == TARGET)
    elif isinstance(node, list) and not is_target:
        for i, value in enumerate(node):
            yield from _leaves(value, f"{prefix}[{i}]")
    else:
        yield prefix, node, is_target


def moved(node, moves: dict[str, str]):
    """``node`` with every string that is one of ``moves``' directories, or a path under it, moved
    to where ``moves`` maps that directory.

    >>> moved({"a": ["/old/run/checkpoints", "/old/runs"], "b": "/old/run"}, {"/old/run": "/new"})
    {'a': ['/new/checkpoints', '/old/runs'], 'b': '/new'}
    >>> moved({"c": "/old/run/cache/x"}, {"/old/run": "/new", "/old/run/cache": "/cache"})
    {'c': '/cache/x'}
    """
    if isinstance(node, dict):
        return {k: moved(v, moves) for k, v in node.items()}
    if isinstance(node, list):
        return [moved(v, moves) for v in node]
    if isinstance(node, str):
        for old, new in sorted(moves.items(), key=lambda m: -len(m[0])):  # the deepest first: a cache in a run
            if node == old or node.startswith(old + "/"):
                return new + node[len(old):]
    return node
