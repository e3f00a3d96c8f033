"""Causal predictions: of whole featurised tracks by the network (``batch``), and of
pose-estimator files streamed through the online estimator (``stream``:
``python -m pedstate.predict``, with the settings read once as ``settings.PredictSettings``)."""
