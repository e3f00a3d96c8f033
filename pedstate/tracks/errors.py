"""Errors for bad input: they name the file, the entry and what to fix."""


class InputError(ValueError):
    """A user's input file or config is wrong; the message says where and how to fix it."""

    def __init__(self, path, entry: str, problem: str, fix: str = ""):
        self.path, self.entry, self.problem, self.fix = str(path), entry, problem, fix
        msg = f"{path}: {entry}: {problem}"
        super().__init__(msg + (f" (fix: {fix})" if fix else ""))
