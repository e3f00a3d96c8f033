"""Stage 8: evaluation beyond the training loop's metrics, sweep outcomes and reports.

``predict``: causal whole-track predictions; ``metrics``: confusion matrix, calibration,
transition latency, flicker, slices; ``protocol``: all of it on one network, with plots;
``command``: ``python -m pedstate.evaluate``; ``status``: a job's outcome in its run
directory; ``jobs`` + ``aggregate``: a multirun read back and grouped for
``python -m pedstate.report``; ``plots``: figures (matplotlib, optional).
Nothing is imported here, so the report command starts without torch.
"""
