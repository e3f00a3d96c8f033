"""The command-line layer every ``python -m pedstate.<command>`` shares: where Hydra finds the
configs, the resolvers they use, and the one wrapper, ``command``, that every command goes through.

A mistake in the user's files, config or overrides (``InputError`` and its subclasses, an
OmegaConf error, an instantiation error caused by one of those, a diverged run) and a full or
failing disk are one line on stderr, ``error: <file or key>: <problem> (fix: ...)``, and exit code
2; ``HYDRA_FULL_ERROR=1`` shows the traceback instead, and in a multirun the error goes on to
Hydra, so that the sweep records the failed job and runs the rest. Any other error, a plain
``ValueError`` from deep in the code included, is a bug: it raises with its traceback.
"""

from __future__ import annotations

import functools
import logging
import os
import sys
from contextlib import contextmanager
from pathlib import Path

from omegaconf import OmegaConf

from pedstate import locations
from pedstate.atomic import disk_error
from pedstate.errors import DivergedError, InputError, root_cause

log = logging.getLogger("pedstate")

# Absolute, so Hydra finds it from any install and any cwd (pedstate/conf in a wheel, conf/ in a
# checkout). A user's own config directory goes before it: --config-dir or hydra.searchpath.
CONFIG_PATH = str(locations.config_dir())
EXIT_USER_ERROR = 2
PACKAGE = Path(__file__).resolve().parent


def register_resolvers() -> None:
    """The resolvers the configs use. Every command registers them; so must a program that
    composes the configs itself (Hydra's compose API)."""
    # Cached per process so every use inside one run resolves to the same value.
    OmegaConf.register_new_resolver("pid", lambda: os.getpid(), use_cache=True, replace=True)
    # The first argument that is set: lets `resume=<run dir>` choose the run directory.
    OmegaConf.register_new_resolver("first", lambda *a: next((x for x in a if x not in (None, "")), None), replace=True)
    # Where the sweep and preset groups live: PEDSTATE_SWEEPS if set, else the shipped sweeps.
    OmegaConf.register_new_resolver("sweeps_dir", lambda: str(locations.sweeps_dir()), replace=True)
    # The shared cache: PEDSTATE_CACHE if set, else the platform's user cache directory.
    OmegaConf.register_new_resolver("cache_dir", lambda: str(locations.cache_dir()), replace=True)


def config_error(err: Exception, config_name: str) -> str:
    """One line for an OmegaConf error (a missing ``???`` value, a wrong type), naming the key.

    >>> from omegaconf.errors import MissingMandatoryValue
    >>> err = MissingMandatoryValue("Missing mandatory value: input")
    >>> err.full_key = "input"
    >>> config_error(err, "predict")
    'input: Missing mandatory value: input (fix: pass input=<value>, see conf/predict.yaml)'
    """
    key = getattr(err, "full_key", "") or "config"
    return f"{key}: {str(err).splitlines()[0]} (fix: pass {key}=<value>, see conf/{config_name}.yaml)"


def user_errors() -> tuple[type[BaseException], ...]:
    """The errors that are the user's to fix. Lightning's own is among them once Lightning is
    loaded (it cannot be raised before), so a command that needs no torch starts without it."""
    from omegaconf.errors import OmegaConfBaseException

    lightning = lightning_exceptions()
    extra = (lightning.MisconfigurationException,) if lightning else ()
    return InputError, DivergedError, OmegaConfBaseException, *extra


def user_error(err: BaseException) -> BaseException | None:
    """The error to show the user as one line, or None where ``err`` is no mistake of theirs.

    Hydra wraps whatever a config's ``_target_`` raised in an ``InstantiationException``. It is the
    user's where Hydra itself found the config wrong (no cause, a target it cannot import), where
    the target raised a user error, and where a library's target refused the config's values (a
    ``TypeError`` or ``ValueError`` raised outside pedstate: Lightning's ``trainer.accelerator=nope``,
    an argument the target does not take); raised by pedstate's own code, those are bugs, shown
    with their traceback. A full or failing disk is the user's to fix too, wherever it was met.

    >>> from hydra.utils import instantiate
    >>> def cause_of(config):
    ...     try:
    ...         instantiate(config)
    ...     except Exception as err:
    ...         return err
    >>> str(user_error(cause_of({"_target_": "pedstate.features.FeatureConfig", "groups": ["wings"]})))[:55]
    'config: features: features.groups: unknown or empty gro'
    >>> type(user_error(cause_of({"_target_": "fractions.Fraction", "numerator": "x"}))).__name__
    'InstantiationException'
    >>> user_error(cause_of({"_target_": "pedstate.online.slots.SlotTable", "max_age": -1})) is None
    True
    """
    from hydra.errors import InstantiationException

    if isinstance(err, InstantiationException):
        cause = err.__cause__
        if cause is None or isinstance(cause, ImportError):
            return err
        if isinstance(cause, (TypeError, ValueError)) and not isinstance(cause, InputError):
            return None if raised_in_pedstate(cause) else err
        return user_error(cause)
    if isinstance(err, user_errors()):
        return err
    return disk_error(err)


def raised_in_pedstate(err: BaseException) -> bool:
    """Whether ``err`` was raised by pedstate's own code (the innermost frame of its traceback)."""
    tb, where = err.__traceback__, None
    while tb is not None:
        where, tb = tb.tb_frame.f_code.co_filename, tb.tb_next
    return where is not None and Path(where).resolve().is_relative_to(PACKAGE)


def lightning_exceptions():
    """Lightning's exceptions module where Lightning is loaded, else None (none of them can occur)."""
    return sys.modules.get("lightning.pytorch.utilities.exceptions")


def message(err: BaseException, config_name: str) -> str:
    """The line a user reads: the root cause of an instantiation error, a config error's key."""
    from hydra.errors import InstantiationException
    from omegaconf.errors import OmegaConfBaseException

    if isinstance(err, InstantiationException):
        err = root_cause(err)
    if isinstance(err, OmegaConfBaseException):
        return config_error(err, config_name)
    return str(err)


class Stopped(KeyboardInterrupt):
    """SIGTERM, raised where a command stands (as Ctrl-C raises KeyboardInterrupt), so that its
    clean-up runs: temporary files are removed, earlier outputs stay whole."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


@contextmanager
def stoppable():
    """Within it, SIGTERM raises ``Stopped`` in the main thread (by default it ends the process
    on the spot, leaving temporary files); ``user_facing`` shows either signal as one line."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        raise Stopped(signum)

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextmanager
def user_facing(config_name: str, multirun: bool = False):
    """Run a command's body: a user error becomes one line and exit code 2 (see the module)."""
    try:
        yield
    except BaseException as err:
        shown = user_error(err)
        if shown is not None and not (multirun or os.environ.get("HYDRA_FULL_ERROR") == "1"):
            line = message(shown, config_name)
            if logging.getLogger().handlers:  # a Hydra command's log file keeps it too
                try:
                    log.error("%s: %s", type(shown).__name__, line)
                except OSError:  # that log file's disk is full
                    pass
            print(f"error: {line}", file=sys.stderr)
            sys.exit(EXIT_USER_ERROR)
        if isinstance(err, KeyboardInterrupt) and not (multirun or os.environ.get("HYDRA_FULL_ERROR") == "1"):
            import signal

            signum = getattr(err, "signum", signal.SIGINT)  # Ctrl-C, or SIGTERM where ``stoppable``
            print(f"error: stopped by {signal.Signals(signum).name}: outputs it had not finished were not written",
                  file=sys.stderr)
            sys.exit(128 + signum)
        # Lightning turns SIGTERM into a SystemExit that would exit 0: say "terminated" instead.
        lightning = lightning_exceptions()
        if lightning and isinstance(err, lightning.SIGTERMException):
            sys.exit(128 + 15)
        raise


def hydra_error(err: Exception, config_name: str) -> str:
    """One line for Hydra's own errors of the command line (an unknown group option or key, an
    override it cannot parse), which Hydra would print over several lines with exit code 1.

    >>> err = Exception("In 'train': Could not find 'model/nope'\\n\\nAvailable options in 'model':\\n\\tgru\\n"
    ...                 "\\tlstm\\nConfig search path:\\n\\tprovider=main, path=file:///conf")
    >>> hydra_error(err, "train")
    "config: In 'train': Could not find 'model/nope' (fix: available options in 'model': gru, lstm)"
    """
    lines = [line.rstrip() for line in str(err).splitlines() if line.strip()]
    lines = lines[:next((i for i, line in enumerate(lines) if line.startswith("Config search path")), len(lines))]
    cause = err.__cause__
    key = getattr(cause, "full_key", "") or "config"
    problem = " ".join([lines[0] if lines else type(err).__name__, *([str(cause).splitlines()[0]] if cause else [])])
    rest = [line.strip() for line in lines[1:]]
    if rest and rest[0].startswith("Available options in"):
        fix = f"{rest[0][0].lower()}{rest[0][1:]} {', '.join(rest[1:])}"
    else:
        fix = " ".join(rest) or f"see conf/{config_name}.yaml, or python -m pedstate.{config_name} --help"
    return f"{key}: {problem} (fix: {fix})"


def one_line_hydra_errors(config_name: str) -> None:
    """Hydra's errors of the command line, met before the task runs, as ``user_facing`` shows a
    user's mistake: one line, exit code 2 (``HYDRA_FULL_ERROR=1``: Hydra's traceback). Hydra has
    no hook for them, so its reporter (``hydra._internal.utils.run_and_report``) is wrapped."""
    from hydra._internal import utils as hydra_utils
    from hydra.errors import ConfigCompositionException, OverrideParseException, SearchPathException

    report = getattr(hydra_utils.run_and_report, "__wrapped__", hydra_utils.run_and_report)

    @functools.wraps(report)
    def run_and_report(func):
        def reported():
            try:
                return func()
            except (ConfigCompositionException, OverrideParseException, SearchPathException) as err:
                if os.environ.get("HYDRA_FULL_ERROR") == "1":
                    raise
                print(f"error: {hydra_error(err, config_name)}", file=sys.stderr)
                sys.exit(EXIT_USER_ERROR)

        return report(reported)

    hydra_utils.run_and_report = run_and_report


def command(config_name: str, hydra: bool = True):
    """The one wrapper of every ``python -m pedstate.<command>``: its user errors are shown as
    ``user_facing`` shows them, other errors raise with their traceback.

    ``hydra=True``: ``task(cfg)`` becomes a Hydra entry point on ``conf/<config_name>.yaml``.
    ``hydra=False``: ``task(argv=None) -> int`` parses its own arguments (argparse) and runs
    within ``user_facing(config_name)``; ``config_name`` is the config its overrides go to, if any.

    Example (``pedstate/export.py``)::

        @command("export")
        def main(cfg):
            export(cfg.ckpt_path or pretrained_checkpoint(), cfg.output, cfg.opset, cfg.tolerance)

    and an argparse command (``pedstate/report.py``, in outline)::

        @command("report", hydra=False)
        def main(argv=None) -> int:
            ap = argparse.ArgumentParser(prog="python -m pedstate.report")
            ap.add_argument("sweep_dir")
            print(report(ap.parse_args(argv).sweep_dir))
            return 0
    """
    if not hydra:
        def decorate_plain(task):
            @functools.wraps(task)
            def main(*args, **kwargs):
                with user_facing(config_name):
                    return task(*args, **kwargs)

            return main

        return decorate_plain

    import hydra as hydra_

    register_resolvers()
    one_line_hydra_errors(config_name)

    def decorate(task):
        @hydra_.main(version_base="1.3", config_path=CONFIG_PATH, config_name=config_name)
        @functools.wraps(task)
        def main(cfg):
            from hydra.core.hydra_config import HydraConfig

            with user_facing(config_name, multirun=HydraConfig.get().mode.name == "MULTIRUN"):
                return task(cfg)

        return main

    return decorate
