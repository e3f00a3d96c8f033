"""A multirun read back (``jobs``), grouped over seeds and folds (``aggregate``) and written as
a report (``report``: ``python -m pedstate.report``). Starts without torch."""
