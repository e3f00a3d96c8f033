"""Predictions -> the evaluation protocol: every metric of a network's causal predictions, with
plots and TensorBoard figures (``protocol``), for a checkpoint on a data source (``run``:
``python -m pedstate.evaluate``) or on labelled pose files (``files``)."""
