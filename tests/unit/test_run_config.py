"""A run directory's config.yaml is data: every ``_target_`` in it, at any depth and after its
interpolations are resolved, is one that pedstate's own configs name, or it is refused by key."""

from __future__ import annotations

import sys

import pytest
from omegaconf import OmegaConf

from pedstate import locations
from pedstate.errors import InputError
from pedstate.locations import PRETRAINED
from pedstate.run_config import allowed_targets, trusted_run_config

SOURCE = "pedstate.data.SyntheticSource"


def refused(tmp_path, text: str, **kwargs) -> InputError:
    path = tmp_path / "config.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        trusted_run_config(path, fix="pass data=...", **kwargs)
    assert str(path) in str(err.value) and "pass data=..." in str(err.value)
    return err.value


def test_the_allowlist_is_the_targets_the_project_configs_name():
    named = set()
    for f in [*locations.config_dir().rglob("*.yaml"), *locations.sweeps_dir().rglob("*.yaml")]:
        named |= {line.split(":", 1)[1].split("#")[0].strip() for line in f.read_text().splitlines()
                  if line.strip().startswith("_target_:")}
    assert allowed_targets() == named
    assert {SOURCE, "lightning.Trainer", "torch.optim.Adam", "pedstate.training.module.MotionStateModule"} <= named


def test_a_genuine_run_config_is_read_whole():
    saved = PRETRAINED / "config.yaml"
    assert OmegaConf.to_container(trusted_run_config(saved)) == OmegaConf.to_container(OmegaConf.load(saved))


@pytest.mark.parametrize("text,key", [
    # the attack: a pickle run by torch.load, its bytes built by base64 and io
    ("data: {_target_: torch.load, f: {_target_: io.BytesIO, _args_: [{_target_: base64.b64decode, "
     "_args_: [gASVAAAA]}]}, weights_only: false}", "data._target_"),
    (f"data: {{_target_: {SOURCE}, f: {{_target_: io.BytesIO}}}}", "data.f._target_"),
    (f"data: {{_target_: {SOURCE}, a: {{b: {{c: {{_target_: os.system}}}}}}}}", "data.a.b.c._target_"),
    (f"data: {{_target_: {SOURCE}, _args_: [1, {{_target_: base64.b64decode, _args_: [x]}}]}}",
     "data._args_[1]._target_"),
    (f"data: {{_target_: {SOURCE}, x: [[{{_target_: os.system}}]]}}", "data.x[0][0]._target_"),
    ("trainer: {_target_: lightning.Trainer, callbacks: [{_target_: shutil.rmtree, path: /}]}",
     "trainer.callbacks[0]._target_"),
    # names that would resolve through a pedstate module to something else are no pedstate target
    ("data: {_target_: pedstate.training.run.shutil.rmtree, path: /}", "data._target_"),
    ("data: {_target_: pedstate.data.SyntheticSource.__init__}", "data._target_"),
    ("data: {_target_: ' pedstate.data.SyntheticSource'}", "data._target_"),
    ("data: {_target_: [os.system]}", "data._target_"),
    ("data: {_target_: {a: os.system}}", "data._target_"),
    ("data: {_target_: null}", "data._target_"),
    # interpolations are resolved before the check: what is checked is what is built
    ("evil: {_target_: os.system, command: touch x}\ndata: ${evil}", "evil._target_"),
    ("t: builtins.exec\ndata: {_target_: '${t}'}", "data._target_"),
    ("data: {_target_: 'pedstate.data.${n}'}\nn: Jaad.__init__", "data._target_"),
    # a resolver that turns text into a dict holding a target
    ("data: \"${oc.decode:'{_target_: os.system, command: touch x}'}\"", "data._target_"),
])
def test_a_target_not_named_by_pedstate_is_refused_by_its_key(tmp_path, text, key):
    err = refused(tmp_path, text)
    assert err.entry == key, err


def test_an_interpolation_into_a_target_is_refused_at_the_key_it_reaches(tmp_path):
    """``data: ${evil}`` with ``evil`` holding the target: refused even where ``evil`` itself is
    nested under a key no command builds."""
    err = refused(tmp_path, "stash: {x: {_target_: os.system, command: touch x}}\ndata: ${stash.x}")
    assert err.entry in ("stash.x._target_", "data._target_")
    assert "os.system" in err.problem


def test_no_target_is_imported_to_check_it(tmp_path):
    refused(tmp_path, "data: {_target_: pedstate_trust_probe.Anything}")
    assert "pedstate_trust_probe" not in sys.modules


@pytest.mark.parametrize("text,key", [
    ("t: os.system\ndata: {_target_: '\\${t}'}", "data._target_"),  # resolves to the text ${t}
    ("x: {a: 1}\ndata: '\\${x}'", "data"),
])
def test_an_escaped_interpolation_that_would_resolve_after_the_check_is_refused(tmp_path, text, key):
    err = refused(tmp_path, text)
    assert err.entry == key and "interpolation" in err.problem


def test_a_command_line_override_vouches_for_its_own_key_only(tmp_path):
    text = f"callbacks: {{signal: {{_target_: tests.helpers.interrupt.SignalAt, x: {{_target_: os.system}}}}}}"
    path = tmp_path / "config.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        trusted_run_config(path, vouched=frozenset({"callbacks.signal._target_"}))
    assert err.value.entry == "callbacks.signal.x._target_"
    path.write_text("callbacks: {signal: {_target_: tests.helpers.interrupt.SignalAt}}")
    cfg = trusted_run_config(path, vouched=frozenset({"callbacks.signal._target_"}))
    assert cfg.callbacks.signal._target_ == "tests.helpers.interrupt.SignalAt"


@pytest.mark.parametrize("text,problem", [
    ("data: {a: 1", "cannot be read"),
    ("data: ${missing.key}", "cannot be read and resolved"),
    ("data: ${oc.env:PEDSTATE_SURELY_UNSET_VARIABLE}", "cannot be read and resolved"),
    ("- a\n- b", "not a mapping"),
])
def test_a_malformed_or_unresolvable_config_is_an_input_error(tmp_path, text, problem):
    assert problem in refused(tmp_path, text).problem


def test_resolved_values_are_what_is_returned(tmp_path):
    path = tmp_path / "config.yaml"
    path.write_text(f"n: 4\nsource: {{_target_: {SOURCE}, num_videos: '${{n}}'}}\ndata: ${{source}}")
    cfg = trusted_run_config(path)
    assert OmegaConf.to_container(cfg.data) == {"_target_": SOURCE, "num_videos": 4}
    assert not OmegaConf.is_interpolation(cfg, "data")


def test_a_run_made_elsewhere_is_read_as_here(tmp_path):
    """Its run directory and cache as saved on another machine: moved to this run's and this cache."""
    path = tmp_path / "config.yaml"
    path.write_text("paths: {output_dir: /home/someone/run, cache_dir: /home/someone/.cache/pedstate}\n"
                    f"data: {{_target_: {SOURCE}, cache_dir: /home/someone/.cache/pedstate}}\n"
                    "callbacks: {last: {dirpath: /home/someone/run/checkpoints}}\nother: /home/someone/runs/x\n")
    cfg = trusted_run_config(path, here={"paths.output_dir": "/here/run", "paths.cache_dir": "/here/cache/"})
    assert cfg.paths == {"output_dir": "/here/run", "cache_dir": "/here/cache"}
    assert cfg.data.cache_dir == "/here/cache" and cfg.callbacks.last.dirpath == "/here/run/checkpoints"
    assert cfg.other == "/home/someone/runs/x"  # not under the run directory: as saved


def test_resume_of_a_copied_run_writes_into_its_directory_here(tmp_path):
    from pedstate.training.run import resumed

    run = tmp_path / "copied_run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "last.ckpt").write_bytes(b"")
    (run / "config.yaml").write_text((PRETRAINED / "config.yaml").read_text())  # saved elsewhere: <run>, /work/...
    here = OmegaConf.create({"resume": str(run), "paths": {"output_dir": str(run), "cache_dir": str(tmp_path / "c")}})
    cfg = resumed(here, [f"resume={run}"])
    assert cfg.paths.output_dir == str(run) and cfg.trainer.default_root_dir == str(run)
    assert {c.dirpath for c in cfg.callbacks.values() if "dirpath" in c} == {str(run / "checkpoints")}
    assert cfg.data.cache_dir == str(tmp_path / "c") and cfg.loader.feature_cache_dir == str(tmp_path / "c/features")
