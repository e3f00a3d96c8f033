"""The errors a user can act on: bad input names the file, the entry and what to fix; a
diverged run says what to change. The command-line layer (``pedstate.cli``) shows them as one
line and exit code 2; any other error is a bug and keeps its traceback.

Validators raise ``InputError`` (or a subclass), never a bare ``ValueError``: a ``ValueError``
from deep in the code is taken for a bug.
"""


class InputError(ValueError):
    """A user's input file or config is wrong; the message says where and how to fix it.

    >>> err = InputError("config", "loader.batch_size", "must be a positive integer, got 0", "e.g. 32")
    >>> str(err)
    'config: loader.batch_size: must be a positive integer, got 0 (fix: e.g. 32)'
    >>> import pickle
    >>> str(pickle.loads(pickle.dumps(err))) == str(err)
    True
    """

    def __init__(self, path, entry: str, problem: str, fix: str = ""):
        self.path, self.entry, self.problem, self.fix = str(path), entry, problem, fix
        msg = f"{path}: {entry}: {problem}"
        super().__init__(msg + (f" (fix: {fix})" if fix else ""))

    def __reduce__(self):
        # whole across processes (Dask workers, the generator's pool): pickle calls cls(*args)
        return type(self), (self.path, self.entry, self.problem, self.fix)


class DiskError(InputError):
    """A file could not be written: its disk is full, over quota or failing (``OSError`` ENOSPC,
    EDQUOT, EIO); ``problem`` begins with what happened ("disk full")."""


class DivergedError(RuntimeError):
    """Training ended with a non-finite or absurd validation loss."""


def root_cause(err: BaseException) -> BaseException:
    """The error ``err`` was raised from (``raise ... from``; Hydra wraps the errors of
    instantiated targets so), else ``err`` itself."""
    return err.__cause__ if err.__cause__ is not None else err


def describe(err: BaseException) -> str:
    """The error in one line with its type, the root cause first (as a run's status.json keeps it).

    >>> try:
    ...     try:
    ...         raise ValueError("model.rnn must be 'gru' or 'lstm'")
    ...     except ValueError as e:
    ...         raise RuntimeError("Error in call to target 'MotionStateNet'") from e
    ... except RuntimeError as e:
    ...     describe(e)
    "ValueError: model.rnn must be 'gru' or 'lstm' (in RuntimeError: Error in call to target 'MotionStateNet')"
    """
    one_line = lambda e: " ".join(f"{type(e).__name__}: {e}".split())  # noqa: E731
    cause = root_cause(err)
    return f"{one_line(cause)} (in {one_line(err)})" if cause is not err else one_line(err)
