"""Score a checkpoint with the test protocol: ``python -m pedstate.evaluate ckpt_path=...``.

Examples:
    python -m pedstate.evaluate ckpt_path=outputs/train/runs/<run>/checkpoints/last.ckpt
    python -m pedstate.evaluate ckpt_path=<...>.ckpt data=jaad data.root=../shared/JAAD subset=test
    python -m pedstate.evaluate input=<pose files> labels=<clip,track,frame,action CSV> [group_by=<regex>]
"""

from __future__ import annotations

from pedstate.cli import command


@command("evaluate")
def main(cfg) -> float:
    from pedstate.evaluation.run import evaluate_checkpoint
    return evaluate_checkpoint(cfg)


if __name__ == "__main__":
    main()
