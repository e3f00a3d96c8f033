"""Render a clip and its predictions: ``python -m pedstate.view input=<poses> [predictions=preds.csv]
[labels=<CSV>] [video=<file>] [output=view.mp4]`` (see conf/view.yaml and ``pedstate.view.cli``)."""

from __future__ import annotations

from pedstate.cli import command, stoppable


@command("view")
def main(cfg) -> list:
    from pedstate.view.cli import view

    with stoppable():  # SIGTERM as Ctrl-C: no half-written video left
        return view(cfg)


if __name__ == "__main__":
    main()
