"""The errors a user can act on: bad input names the file, the entry and what to fix; a
diverged run says what to change. The command-line layer (``pedstate.cli``) shows them as one
line and exit code 2."""


class InputError(ValueError):
    """A user's input file or config is wrong; the message says where and how to fix it."""

    def __init__(self, path, entry: str, problem: str, fix: str = ""):
        self.path, self.entry, self.problem, self.fix = str(path), entry, problem, fix
        msg = f"{path}: {entry}: {problem}"
        super().__init__(msg + (f" (fix: {fix})" if fix else ""))


class DiskError(InputError):
    """A file could not be written: its disk is full, over quota or failing (``OSError`` ENOSPC,
    EDQUOT, EIO); ``problem`` begins with what happened ("disk full")."""


class DivergedError(RuntimeError):
    """Training ended with a non-finite or absurd validation loss."""
