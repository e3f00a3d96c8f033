"""Per-frame walking/standing for pose-estimator output:
``python -m pedstate.predict input=<poses> output=preds.csv [ckpt_path=...]``.

Writes one row per (clip, track, frame): ``clip,track,frame,p_walking,state``, causally, as the
streaming estimator would online (``pedstate.prediction.stream``). Without ``ckpt_path``: the
shipped model (``pedstate.pretrained``). ``engine=dask`` predicts the clips on Dask workers
(``pedstate.prediction.corpus``): the same rows.
"""

from __future__ import annotations

from pedstate.cli import command, stoppable


@command("predict")
def main(cfg) -> int:
    from pedstate.prediction.stream import engine_name, predict_files

    if engine_name(cfg) == "dask":
        from pedstate.prediction.corpus import predict_corpus as predict_files
    with stoppable():  # SIGTERM as Ctrl-C: one line, the earlier output whole, no temporary file left
        return predict_files(cfg)


if __name__ == "__main__":
    main()
