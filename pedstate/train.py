"""Train (and test) a motion-state model: ``python -m pedstate.train [overrides]``.

Examples:
    python -m pedstate.train                                   # embedded default data
    python -m pedstate.train features=no_angle model=lstm optimizer=adamw
    python -m pedstate.train experiment=paper data=jaad data.root=../shared/JAAD
    python -m pedstate.train resume=outputs/train/runs/<run>   # continue a stopped run
"""

from __future__ import annotations

from pedstate.cli import command


@command("train")
def main(cfg) -> float | None:
    # torch and Lightning load here, not at import: --help, --cfg and config errors need neither.
    from hydra.core.hydra_config import HydraConfig

    from pedstate.training.run import train

    return train(cfg, HydraConfig.get().overrides.task)


if __name__ == "__main__":
    main()
