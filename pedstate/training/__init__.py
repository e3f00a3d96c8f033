"""The training run: the LightningModule (``module``), its callbacks, one run from a composed
config (``run``), its life cycle on disk (``lifecycle``: status.json), TensorBoard's HPARAMS
session, and the shipped model's rebuild (``shipped``). Nothing is imported here, so the report
command reads a run's status without torch."""
