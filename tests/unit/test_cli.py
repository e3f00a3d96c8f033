"""The one wrapper of every command (``pedstate.cli.command``): a user's mistake is one line and
exit code 2, any other error (a plain ValueError included) raises with its traceback."""

from __future__ import annotations

import ast
import errno
from pathlib import Path

import pytest
from hydra.errors import InstantiationException

from pedstate.cli import command
from pedstate.errors import DivergedError, InputError

PACKAGE = Path(__file__).resolve().parents[2] / "pedstate"


def failing(err: BaseException):
    @command("demo", hydra=False)
    def main(argv=None) -> int:
        raise err

    return main


def instantiation_error(cause: BaseException) -> InstantiationException:
    try:
        raise InstantiationException("Error in call to target 'pedstate.model.MotionStateNet'") from cause
    except InstantiationException as err:
        return err


@pytest.mark.parametrize("err, line", [
    (InputError("poses.json", "entry 3", "no keypoints", "re-run the pose estimator"),
     "error: poses.json: entry 3: no keypoints (fix: re-run the pose estimator)"),
    (DivergedError("training diverged: val/loss is nan"), "error: training diverged: val/loss is nan"),
    (OSError(errno.ENOSPC, "No space left on device", "/run/metrics.json"),
     "error: /run/metrics.json: output: disk full (No space left on device) "
     "(fix: free space on that disk, or write to another one)"),
    (instantiation_error(InputError("config", "model", "model.rnn must be 'gru' or 'lstm', got 'rnn'")),
     "error: config: model: model.rnn must be 'gru' or 'lstm', got 'rnn'"),
])  # fmt: skip
def test_a_user_error_is_one_line_and_exit_code_2(err, line, capsys):
    with pytest.raises(SystemExit) as stop:
        failing(err)([])
    assert stop.value.code == 2
    assert capsys.readouterr().err.splitlines() == [line]


def instantiated(config: dict) -> BaseException:
    from hydra.utils import instantiate

    try:
        instantiate(config)
    except Exception as err:
        return err
    raise AssertionError(f"{config} was built")


def test_a_library_target_refusing_the_configs_values_is_one_line(capsys):
    # a ValueError that torch or Lightning raises for a setting (trainer.accelerator=nope): the config's
    with pytest.raises(SystemExit) as stop:
        failing(instantiated({"_target_": "fractions.Fraction", "numerator": "x"}))([])
    assert stop.value.code == 2
    assert capsys.readouterr().err.splitlines() == ["error: Invalid literal for Fraction: 'x'"]


@pytest.mark.parametrize("err", [
    ValueError("a bug deep in the code"),
    instantiated({"_target_": "pedstate.online.slots.SlotTable", "max_age": -1}),  # pedstate's own ValueError
    KeyError("x"),
    PermissionError(errno.EACCES, "Permission denied", "/x"),
])  # fmt: skip
def test_any_other_error_keeps_its_traceback(err, capsys):
    with pytest.raises(type(err)):
        failing(err)([])
    assert "error:" not in capsys.readouterr().err


def test_a_plain_command_returns_its_exit_code_and_keeps_its_name():
    @command("demo", hydra=False)
    def main(argv=None) -> int:
        """Doc."""
        return 3

    assert main([]) == 3 and main.__name__ == "main" and main.__doc__ == "Doc."


def command_modules() -> list[Path]:
    """Every module that ``python -m`` runs: a package's ``__main__.py`` and every top-level module
    with a ``__main__`` block."""
    return sorted(p for p in PACKAGE.rglob("*.py")
                  if p.name == "__main__.py" or 'if __name__ == "__main__":' in p.read_text())


@pytest.mark.parametrize("path", command_modules(), ids=lambda p: str(p.relative_to(PACKAGE.parent)))
def test_every_command_goes_through_the_wrapper(path):
    tree = ast.parse(path.read_text())
    mains = [f for f in tree.body if isinstance(f, ast.FunctionDef) and f.name == "main"]
    assert mains, f"{path}: no main()"
    decorators = [d.func.id for d in mains[0].decorator_list if isinstance(d, ast.Call) and isinstance(d.func, ast.Name)]
    assert "command" in decorators, f"{path}: main() is not decorated with pedstate.cli.command"


def test_the_commands_found_are_all_of_them():
    names = {".".join(p.relative_to(PACKAGE.parent).with_suffix("").parts).removesuffix(".__main__")
             for p in command_modules()}
    assert {"pedstate.train", "pedstate.report", "pedstate.bench", "pedstate.link_quality", "pedstate.synthetic",
            "pedstate.view", "pedstate.motion", "pedstate.pretrained"} <= names


def test_every_command_is_in_the_readme():
    readme = (PACKAGE.parent / "README.md").read_text()
    listed = readme.split("Entry points:", 1)[1].split("\n\n", 1)[0]
    for p in command_modules():
        name = ".".join(p.relative_to(PACKAGE.parent).with_suffix("").parts).removesuffix(".__main__")
        assert f"`python -m {name}`" in listed, f"{name} is missing from the README's entry points"
