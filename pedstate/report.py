"""One table from a finished multirun: ``python -m pedstate.report <multirun dir>``.

Writes report.md, report.csv and plots/ into that directory and prints the Markdown
(``pedstate.reporting.report``): one row per configuration, mean ± std over seeds and folds.
``--split val`` scores each job's best checkpoint on its validation subset instead, ``--split
last`` its last epoch there.
"""

from __future__ import annotations

import argparse
import sys

from pedstate.cli import command
from pedstate.reporting.jobs import SPLITS


@command("report", hydra=False)
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pedstate.report", description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep_dir", help="a multirun directory, e.g. outputs/train/multiruns/<time>_ablation_<pid>")
    ap.add_argument("--no-plots", action="store_true", help="skip the bar chart")
    ap.add_argument("--split", choices=list(SPLITS), default=None,
                    help="val: the best checkpoints' validation metrics (choose settings on these); "
                         "last: the last epochs' (no epoch chosen on the validation frames); "
                         "default: test, or val for a sweep that ran no test (sweep=cv)")
    args = ap.parse_args(argv)
    from pedstate.reporting.report import report

    print(report(args.sweep_dir, plots=not args.no_plots, split=args.split))
    return 0


if __name__ == "__main__":
    sys.exit(main())
