"""The model that ships with pedstate: the default run with the ``scale`` group and averaged
weights on the embedded default data.

The files beside this module are written by ``python -m pedstate.pretrained`` (one command, the
same seed, the same files):

  model.onnx, model.json, model.npz   the export (``pedstate.export``): runs without torch
  model.ckpt                          the network's weights and configuration (no optimizer
                                      state), for ``evaluate``, ``export`` and ``init_weights``
  config.yaml                         the training run's composed config
  metrics.json                        its metrics on the generated test videos, its temperature
                                      fit and each run it was built from (``members``)

``predict``, ``evaluate`` and ``export`` use it when no ``ckpt_path`` is given, and so does
``OnlineEstimator.from_pretrained()``; ``pedstate.locations.pretrained_files`` finds them.
"""
