"""The import graph runs one way: each package imports only from the layers below it, and no two
modules import each other (directly or round a longer loop). Read from the source with ``ast``;
imports inside functions count as much as those at the top. A package's ``__main__`` stands in
its package's layer (see ``runs_up``)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "pedstate"
# Bottom to top. One entry per layer; a name is a top-level module or package of pedstate.
LAYERS = [
    "errors", "atomic", "rundir", "locations", "run_config", "overrides", "progress", "cache",  # shared by every stage
    "tracks",       # source files -> tracks
    "motion",       # real motion: BVH -> labelled COCO-17 3D joints, the shipped library
    "synthetic",    # the embedded default, written as real source files
    "features",     # tracks -> features
    "sequences",    # features -> sequences
    "data",         # track sources + DataModule -> batches
    "model",        # the network, rebuilt from checkpoints
    "metrics",      # every score
    "online",       # the streaming estimator and its export
    "prediction",   # causal predictions of files and of sequences
    "view",         # clips drawn: skeletons by state, p_walking timelines, video in and out
    "evaluation",   # the evaluation protocol, plots, TensorBoard figures
    "training",     # LightningModule, callbacks, the run and its life cycle
    "reporting",    # sweeps read back, the report
    "cli",          # the command-line layer
]
# The commands: each module here, and every module of these packages, may import anything below it.
COMMANDS = {"train", "evaluate", "calibrate", "ensemble", "predict", "export", "report", "bench", "pretrained",
            "link_quality", "compare"}
# A library package's __main__ (``python -m pedstate.<package>``) stands in its package's layer: it
# may import its own package, the layers below, and the command-line layer every command shares.
COMMAND_LINE = "cli"


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path, name: str, modules: set[str]) -> set[str]:
    """The pedstate modules that module ``name`` (at ``path``) imports. ``from a import b`` is an
    import of module ``a.b`` where there is one, else of ``a``; relative imports are resolved."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]

    def module(dotted):
        while dotted not in modules and "." in dotted:
            dotted = dotted.rsplit(".", 1)[0]
        return dotted

    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {module(a.name) for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, *filter(None, [base])])
            found |= {f"{base}.{a.name}" if f"{base}.{a.name}" in modules else module(base) for a in node.names}
    return {m for m in found if m.startswith("pedstate")} - {name}


def graph() -> dict[str, set[str]]:
    """module -> the pedstate modules it imports."""
    files = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {m: imports(p, m, set(files)) for m, p in files.items()}


def is_main(module: str) -> bool:
    return module.rsplit(".", 1)[-1] == "__main__"


def layer(module: str) -> int:
    """The index in LAYERS of the module's package (a ``__main__``'s too); a command's: above them all."""
    parts = module.split(".")
    top = parts[1] if len(parts) > 1 else ""
    if top in COMMANDS or top == "__main__":
        return len(LAYERS)
    if top not in LAYERS:
        raise AssertionError(f"{module}: pedstate.{top} is in no layer of LAYERS (tests/unit/test_layers.py)")
    return LAYERS.index(top)


def runs_up(module: str, target: str) -> bool:
    """Whether ``module`` importing ``target`` goes against the layers: a higher layer, or a ``__main__``
    (a command is run, never imported). A ``__main__`` may also import the command-line layer."""
    if target == "pedstate":
        return False
    if is_main(target):
        return True
    if is_main(module) and target.split(".")[1] == COMMAND_LINE:
        return False
    return layer(target) > layer(module)


def upward(edges: dict[str, set[str]]) -> set[str]:
    """The imports that run up, as "module -> target"."""
    return {f"{m} -> {t}" for m, targets in edges.items() for t in targets if runs_up(m, t)}


def cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """One loop of imports, if the graph has any (depth-first search)."""
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for t in sorted(edges.get(m, ())):
            if state.get(t) == "open":
                return stack[stack.index(t):] + [t]
            if t not in state and (found := visit(t)):
                return found
        state[m] = "done"
        stack.pop()
        return None

    for m in sorted(edges):
        if m not in state and (found := visit(m)):
            return found
    return None


def test_every_import_runs_down_the_layers():
    found = upward(graph())
    assert not found, "imports from a lower layer to a higher one:\n" + "\n".join(sorted(found))


def test_no_modules_import_each_other():
    edges = {m: {t for t in ts if t != "pedstate"} for m, ts in graph().items()}
    assert cycle(edges) is None, " -> ".join(cycle(edges))


@pytest.mark.parametrize("edges,expected", [
    ({"a": {"b"}, "b": {"c"}, "c": set()}, None),
    ({"a": {"b"}, "b": {"a"}}, ["a", "b", "a"]),
    ({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}, ["a", "b", "c", "a"]),
])
def test_the_cycle_finder_itself(edges, expected):
    assert cycle(edges) == expected


def test_the_layer_check_sees_an_upward_import(tmp_path):
    """The reader sees a function-level import from a stage into a later one."""
    module = tmp_path / "example.py"
    module.write_text("def f():\n    from pedstate.training.run import train\n    from pedstate.tracks import jaad\n")
    found = imports(module, "pedstate.tracks.example", set(graph()))
    assert found == {"pedstate.training.run", "pedstate.tracks.jaad"}
    assert layer("pedstate.training.run") > layer("pedstate.tracks.example")


@pytest.mark.parametrize("module,target,up", [
    ("pedstate.synthetic.__main__", "pedstate.data.sources", True),  # a library command reaching up
    ("pedstate.view.__main__", "pedstate.training.run", True),
    ("pedstate.synthetic.__main__", "pedstate.synthetic.dataset", False),  # its own package
    ("pedstate.synthetic.__main__", "pedstate.synthetic", False),
    ("pedstate.synthetic.__main__", "pedstate.tracks.jaad", False),  # a layer below
    ("pedstate.synthetic.__main__", "pedstate.cli", False),  # the wrapper every command shares
    ("pedstate.bench.__main__", "pedstate.training.run", False),  # a command package's
    ("pedstate.train", "pedstate.reporting.report", False),  # a command
    ("pedstate.synthetic.dataset", "pedstate.synthetic.__main__", True),  # a command is not imported
    ("pedstate.train", "pedstate.view.__main__", True),
    ("pedstate.tracks.jaad", "pedstate.cli", True),  # the command-line layer is for commands only
])
def test_where_a_main_module_stands(module, target, up):
    assert runs_up(module, target) is up
