"""predict's settings, read from a config once and checked: the model, how pose files are read
and linked into tracks, and the state rule. ``python -m pedstate.predict`` and
``python -m pedstate.evaluate input=...`` both predict with them, so both give the same rows.

Example:
    >>> from omegaconf import OmegaConf
    >>> s = PredictSettings.of(OmegaConf.create({"ckpt_path": None, "format": "auto", "backend": "numpy",
    ...     "max_gap": 12, "min_similarity": 0.3, "min_length": 1, "max_age": 30, "image_width": 1920,
    ...     "threshold": 0.5, "hysteresis": {"enter": 0.8, "leave": 0.2}, "strict": False}))
    >>> s.states, s.max_gap
    (Hysteresis(enter=0.8, leave=0.2), 12)
"""

from __future__ import annotations

from dataclasses import dataclass

from pedstate.errors import InputError
from pedstate.online.hysteresis import Hysteresis, state_rule
from pedstate.tracks.formats import READERS

FORMATS = ("auto", *READERS)


@dataclass(frozen=True)
class PredictSettings:
    """What predicting a clip needs; ``states`` is the state column's rule (``state_rule``)."""

    ckpt_path: str | None
    format: str
    backend: str
    max_gap: int
    min_similarity: float
    min_length: int
    max_age: int
    image_width: float
    strict: bool
    states: Hysteresis

    @classmethod
    def of(cls, cfg) -> PredictSettings:
        """The settings of predict's (or evaluate's) config; a wrong one is an InputError naming
        its key, before any file is read or model loaded."""
        from pedstate.tracks.linking import check_linking

        if cfg.format not in FORMATS:
            raise InputError("config", "format", f"unknown pose format {cfg.format!r}", f"choose from {list(FORMATS)}")
        states = state_rule(cfg.threshold, cfg.get("hysteresis"))
        check_linking(cfg.max_gap, cfg.min_similarity, cfg.min_length)  # also where the input has ids: said at once
        return cls(cfg.ckpt_path, cfg.format, cfg.backend, cfg.max_gap, cfg.min_similarity, cfg.min_length,
                   cfg.max_age, cfg.image_width, bool(cfg.strict), states)
