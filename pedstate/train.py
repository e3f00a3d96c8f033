"""Train (and test) a motion-state model: ``python -m pedstate.train [overrides]``.

Examples:
    python -m pedstate.train                                   # embedded default data
    python -m pedstate.train features=no_angle model=lstm optimizer=adamw
    python -m pedstate.train experiment=paper data=jaad data.root=../shared/JAAD
"""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from pedstate.config import CONFIG_PATH


@hydra.main(version_base="1.3", config_path=CONFIG_PATH, config_name="train")
def main(cfg: DictConfig) -> float | None:
    from pedstate.training.run import train

    return train(cfg)


if __name__ == "__main__":
    main()
