"""What a run shows in TensorBoard, read back with TensorBoard's own event reader and hparams plugin."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from tests.helpers.cli import TINY, run_cli

pytest.importorskip("tensorboard")
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: E402
from tensorboard.plugins.hparams import api_pb2, metadata  # noqa: E402

EPOCHS = 3
# plots on; the step schedule decays every update so the learning rate moves within the run
OVERRIDES = [*TINY, f"trainer.max_epochs={EPOCHS}", "plots=true", "scheduler.factory.step_size=1", "model.dropout=0.3"]


def events(tb_dir: Path) -> EventAccumulator:
    return EventAccumulator(str(tb_dir), size_guidance={"scalars": 0, "images": 0, "tensors": 0}).Reload()


def hparams(ea: EventAccumulator):
    content = ea.PluginTagToContent(metadata.PLUGIN_NAME)
    return (metadata.parse_experiment_plugin_data(content[metadata.EXPERIMENT_TAG]),
            metadata.parse_session_start_info_plugin_data(content[metadata.SESSION_START_INFO_TAG]),
            metadata.parse_session_end_info_plugin_data(content[metadata.SESSION_END_INFO_TAG]))


def last(ea: EventAccumulator, tag: str) -> float:
    return ea.Scalars(tag)[-1].value


def result(tag: str) -> str:
    """Where a one-point figure is: ``test/auroc`` -> ``z_results/test/auroc``."""
    return f"z_results/{tag}"


def text(ea: EventAccumulator, name: str) -> str:
    return ea.Tensors(f"{name}/text_summary")[-1].tensor_proto.string_val[0].decode()


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("tensorboard")
    run_cli("pedstate.train", *OVERRIDES, f"hydra.run.dir={base}/run", cache=base / "cache")
    return base / "run"


@pytest.fixture(scope="module")
def ea(run) -> EventAccumulator:
    return events(run / "tensorboard")


@pytest.fixture(scope="module")
def metrics(run) -> dict:
    return json.loads((run / "metrics.json").read_text())


def test_one_hparams_session_with_the_config_as_real_types(run, ea, metrics):
    experiment, start, end = hparams(ea)
    hp = {k: start.hparams[k] for k in start.hparams}
    assert set(yaml.safe_load((run / "tensorboard" / "hparams.yaml").read_text())) == set(hp)  # Lightning's record
    assert hp["model.dropout"].number_value == pytest.approx(0.3)
    assert hp["trainer.max_epochs"].number_value == EPOCHS
    assert hp["loader.flip"].WhichOneof("kind") == "bool_value" and hp["loader.flip"].bool_value is True
    assert hp["features.dynamic"].WhichOneof("kind") == "bool_value"
    assert hp["model.rnn"].string_value == "gru"
    assert hp["features.groups"].string_value == "position,distance,angle,angle_dynamic"
    for key in ("loader.batch_size", "optimizer.weight_decay", "loader.balance", "model.num_layers",
                "scheduler.factory.gamma", "data.num_videos", "seed"):
        assert key in hp, key
    assert "model.dropout=0.3" in hp["overrides"].string_value
    info = {h.name: h for h in experiment.hparam_infos}
    assert set(info) == set(hp)
    assert info["model.dropout"].differs and not info["model.rnn"].differs  # overridden keys shown first
    assert info["loader.flip"].type == api_pb2.DATA_TYPE_BOOL
    # metrics: the best checkpoint's validation figures first, the test beside them; each a logged scalar
    names = [m.display_name for m in experiment.metric_infos]
    assert names[0] == "best_val/balanced_accuracy" and "test/balanced_accuracy" in names and "best_val/loss" in names
    assert max(i for i, n in enumerate(names) if n.startswith("best_val/")) < names.index("test/balanced_accuracy")
    scalars = set(ea.Tags()["scalars"])
    assert {m.name.tag for m in experiment.metric_infos} == {result(n) for n in names} <= scalars
    assert last(ea, result("best_val/balanced_accuracy")) == pytest.approx(metrics["best_val"]["balanced_accuracy"])
    assert last(ea, result("best_val/loss")) == pytest.approx(metrics["best_val"]["loss"])
    assert last(ea, result("best_val/epoch")) == metrics["best_epoch"]
    assert last(ea, result("test/balanced_accuracy")) == pytest.approx(metrics["test"]["balanced_accuracy"], abs=1e-6)
    assert end.status == api_pb2.STATUS_SUCCESS


def test_no_step_zero_copies_and_no_constant_series(ea):
    scalars = ea.Tags()["scalars"]
    assert not [t for t in scalars if t.startswith("hparams/")]
    for flat in ("epoch", "val/frames", "val/walking_fraction", result("test/frames"), result("test/walking_fraction")):
        assert flat not in scalars, flat
    assert not [t for t in scalars if t.startswith(("test/", "best_val/"))]  # gathered under z_results/
    for tag in (t for t in scalars if t.startswith("z_results/")):
        (point,) = ea.Scalars(tag)  # one figure of the tested network, at the step training ended
        assert point.step > 0, tag


def test_per_epoch_training_curves_and_the_best_epoch(ea, metrics):
    for tag in ("train/loss", "train/balanced_accuracy", "train/standing_recall", "val/loss",
                "val/balanced_accuracy", "val/best_balanced_accuracy", "val/best_epoch", "train/lr_factor"):
        assert len(ea.Scalars(tag)) == EPOCHS, tag
    assert [e.step for e in ea.Scalars("train/loss")] == [e.step for e in ea.Scalars("val/balanced_accuracy")]
    best = [e.value for e in ea.Scalars("val/best_balanced_accuracy")]
    val = [e.value for e in ea.Scalars("val/balanced_accuracy")]
    assert best == pytest.approx([max(val[: i + 1]) for i in range(EPOCHS)])
    assert last(ea, "val/best_epoch") == metrics["best_epoch"] and val[metrics["best_epoch"]] == max(val)
    # train/epoch maps steps to epochs; train/loss_step has a point at every update
    epochs = ea.Scalars("train/epoch")
    assert len({e.step for e in epochs}) == len(epochs) and sorted({e.value for e in epochs}) == list(range(EPOCHS))
    assert len(ea.Scalars("train/loss_step")) == ea.Scalars("train/loss")[-1].step + 1
    factors = [e.value for e in ea.Scalars("train/lr_factor")]
    assert factors[0] < 1.0 and factors == sorted(factors, reverse=True) and len(set(factors)) == EPOCHS
    assert last(ea, "train/lr") == pytest.approx(1e-3 * factors[-1])


def test_evaluation_figures_are_test_scalars(ea, metrics):
    ev = metrics["evaluation"]
    assert last(ea, result("test/ece")) == pytest.approx(ev["ece"])
    assert last(ea, result("test/flicker_per_100")) == pytest.approx(ev["flicker"]["predicted_per_100"])
    assert last(ea, result("test/latency_missed")) == ev["transition_latency_frames"]["missed"]
    if "median" in ev["transition_latency_frames"]:
        assert last(ea, result("test/latency_median_frames")) == ev["transition_latency_frames"]["median"]
    assert last(ea, result("test/standing_average_precision")) == \
        pytest.approx(metrics["test"]["standing_average_precision"])
    assert last(ea, result("test/loss")) == pytest.approx(metrics["test"]["loss"])
    for group in ("occlusion", "height"):  # the slices' own names (">=200px"), as metrics.json has them
        for name, m in ((n, m) for n, m in ev["slices"][group].items() if "walking_recall" in m):
            assert last(ea, result(f"test/slice_{group}_{name}/walking_recall")) == pytest.approx(m["walking_recall"])
    assert {result(f"test/{n}") for n in ("confusion_matrix", "pr_curve", "reliability", "timelines", "slices")} \
        <= set(ea.Tags()["images"])


def test_time_series_opens_on_the_curves(ea):
    """TensorBoard's TIME SERIES groups cards by the tag's first segment, sorted as its frontend sorts
    (digits and "/" before other characters, else by character), and opens the first two groups."""
    def key(tag):  # the frontend's compare for tags without digits: "/" first, then by character
        return [(0, c) if c == "/" else (1, c) for c in tag]

    tags = [*ea.Tags()["scalars"], *ea.Tags()["images"]]
    groups = list(dict.fromkeys(t.split("/", 1)[0] for t in sorted(tags, key=key)))
    assert groups == ["train", "val", "z_results"]


def test_custom_scalars_put_train_beside_val(ea):
    from tensorboard.plugins.custom_scalar import layout_pb2, metadata as cs_metadata

    (event,) = ea.Tensors(cs_metadata.CONFIG_SUMMARY_TAG)
    layout = layout_pb2.Layout.FromString(event.tensor_proto.string_val[0])
    charts = {c.title: list(c.multiline.tag) for cat in layout.category for c in cat.chart}
    scalars = ea.Tags()["scalars"]
    import re
    pairs = {"loss": ("train/loss", "val/loss"),
             "balanced accuracy": ("train/balanced_accuracy", "val/balanced_accuracy")}
    for title, (train_tag, val_tag) in pairs.items():
        shown = {t for t in scalars if any(re.search(rx, t) for rx in charts[title])}
        assert shown == {train_tag, val_tag}, (title, shown)


def test_hparams_rows_carry_their_run_names_and_settings_only(run, ea):
    experiment, start, _ = hparams(ea)
    assert start.group_name == run.name  # the Trial ID column: the run directory
    names = [h.name for h in experiment.hparam_infos]
    assert not [n for n in names if n.rsplit(".", 1)[-1] in ("_target_", "_partial_", "_convert_")]
    assert not [n for n in names if n.startswith(("paths.", "module.net.", "module.optimizer."))]
    assert not [n for n in names if isinstance(start.hparams[n].string_value, str)
                and start.hparams[n].string_value.startswith("/")]  # no absolute paths
    assert "model.hidden_size" in names and "optimizer.lr" in names and "data.library_fraction" not in names
    assert names[0] == "overrides" and names.index("seed") < names.index("model.rnn") < names.index("optimizer.lr") \
        < names.index("loader.batch_size")


def test_ties_go_to_the_lower_validation_loss(ea, metrics):
    ba = [e.value for e in ea.Scalars("val/balanced_accuracy")]
    loss = [e.value for e in ea.Scalars("val/loss")]
    tied = [i for i, v in enumerate(ba) if v == max(ba)]
    assert metrics["best_epoch"] == min(tied, key=lambda i: (loss[i], -i))


def test_calibration_fitted_on_val_is_in_the_checkpoint_and_metrics(run, ea, metrics):
    import torch

    cal = metrics["calibration"]
    ckpt = torch.load(metrics["best_checkpoint"], map_location="cpu", weights_only=True)
    assert float(ckpt["state_dict"]["net.temperature"]) == pytest.approx(cal["temperature"])
    assert cal["nll_after"] <= cal["nll_before"] + 1e-9  # the fit's own objective, on val
    assert cal["test"]["ece_after"] == pytest.approx(metrics["evaluation"]["ece"], abs=1e-6)  # the test is calibrated
    assert last(ea, result("calibration/temperature")) == pytest.approx(cal["temperature"])
    assert "| calibration/temperature |" in text(ea, "results")


def test_config_and_summary_text(run, ea, metrics):
    shown = text(ea, "config")
    assert shown.startswith("```yaml") and yaml.safe_load(shown.strip("`").removeprefix("yaml")) == \
        yaml.safe_load((run / "config.yaml").read_text())
    summary = text(ea, "summary")
    assert f"best epoch {metrics['best_epoch']} of {EPOCHS}" in summary
    assert f"balanced accuracy {metrics['test']['balanced_accuracy']:.3f}" in summary


def test_metrics_json_names_the_checkpoint_and_explains_its_frames(run, metrics):
    assert metrics["tested_checkpoint"] == metrics["best_checkpoint"]
    assert f"best-epoch{metrics['best_epoch']:03d}" in metrics["best_checkpoint"]
    assert metrics["test"]["loss"] > 0
    ev = metrics["evaluation"]
    assert "metrics" not in ev and "majority_baseline" not in ev  # they are "test" and "majority_baseline"
    frames = ev["frames"]
    assert frames["scored"] == metrics["test"]["frames"] and frames["predicted"] == frames["scored"] + frames["unscored"]
    assert "data.max_occlusion" in frames["note"]
    log = (run / "train.log").read_text().strip().splitlines()
    assert "summary: best epoch" in log[-3] and "majority baseline" in log[-2] and "wall time" in log[-1]


def test_figures_fit_a_tensorboard_card(ea):
    for tag in ea.Tags()["images"]:
        image = ea.Images(tag)[-1]
        assert image.width <= 720, (tag, image.width)  # shown whole, text readable, in a card of the images tab


def test_evaluate_run_shows_the_same_figures(run, metrics, tmp_path):
    run_cli("pedstate.evaluate", f"ckpt_path={metrics['best_checkpoint']}", f"hydra.run.dir={tmp_path}/ev",
            cache=run.parent / "cache")
    ev = events(tmp_path / "ev" / "tensorboard")
    trained = events(run / "tensorboard").Tags()["images"]
    figures = {t for t in ev.Tags()["images"] if not t.startswith("worst_clips/")}
    assert {t.removeprefix("z_results/") for t in trained} == figures
    assert len(ev.Tags()["images"]) > len(figures)  # and evaluate's worst clips beside them
    assert last(ev, "test/balanced_accuracy") == pytest.approx(metrics["test"]["balanced_accuracy"], abs=1e-5)
    assert last(ev, "test/ece") == pytest.approx(metrics["evaluation"]["ece"], abs=1e-6)
    assert "checkpoint" in text(ev, "evaluation")


def session_groups(logdir: Path) -> list[dict]:
    """The HPARAMS tab's rows for ``tensorboard --logdir <logdir>``, from TensorBoard's hparams plugin."""
    from tensorboard.backend.event_processing import data_provider, plugin_event_multiplexer
    from tensorboard.plugins import base_plugin
    from tensorboard.plugins.hparams import hparams_plugin
    from werkzeug.test import Client
    from werkzeug.wrappers import Response

    mux = plugin_event_multiplexer.EventMultiplexer()
    mux.AddRunsFromDirectory(str(logdir))
    mux.Reload()
    context = base_plugin.TBContext(logdir=str(logdir), multiplexer=mux,
                                    data_provider=data_provider.MultiplexerDataProvider(mux, str(logdir)))
    app = hparams_plugin.HParamsPlugin(context).get_plugin_apps()["/session_groups"]
    request = {"startIndex": 0, "sliceSize": 100, "allowedStatuses": ["STATUS_SUCCESS"], "colParams": [],
               "aggregationType": "AGGREGATION_AVG"}
    reply = Client(app, Response).post("/session_groups", data=json.dumps(request), content_type="application/json")
    assert reply.status_code == 200, reply.get_data()
    return json.loads(reply.get_data())["sessionGroups"]


def test_a_sweeps_jobs_are_hparams_sessions(run, tmp_path):
    sweep = tmp_path / "sweep"
    run_cli("pedstate.train", "-m", *TINY, "trainer.max_epochs=1", "model.hidden_size=16,32",
            f"hydra.sweep.dir={sweep}", cache=run.parent / "cache")
    groups = session_groups(sweep)
    assert sorted(s["name"] for g in groups for s in g["sessions"]) == ["0/tensorboard", "1/tensorboard"]
    assert sorted(g["name"] for g in groups) == [f"{sweep.name}/0", f"{sweep.name}/1"]  # the Trial ID: sweep/job
    assert sorted(g["hparams"]["model.hidden_size"] for g in groups) == [16, 32]
    for g in groups:
        job = json.loads((sweep / g["sessions"][0]["name"].split("/")[0] / "metrics.json").read_text())
        values = {v["name"]["tag"]: v["value"] for v in g["metricValues"]}
        assert values[result("best_val/balanced_accuracy")] == pytest.approx(job["best_val"]["balanced_accuracy"])
        assert values[result("test/balanced_accuracy")] == pytest.approx(job["test"]["balanced_accuracy"], abs=1e-6)


def test_evaluation_scalars_go_to_writers_or_lightning_loggers(tmp_path):
    from lightning.pytorch.loggers import TensorBoardLogger
    from torch.utils.tensorboard import SummaryWriter

    from pedstate.evaluation.tensorboard import log_scalars

    logger = TensorBoardLogger(str(tmp_path), name="logger", version="")
    writer = SummaryWriter(str(tmp_path / "writer"))
    log_scalars([logger, writer], {"test/ece": 0.25}, step=7)
    for d in (tmp_path / "logger", tmp_path / "writer"):
        (point,) = events(d).Scalars("test/ece")
        assert (point.step, point.value) == (7, 0.25)


def test_the_last_checkpoint_is_calibrated_too_and_a_resumed_fit_trains_uncalibrated(run, metrics):
    """last.ckpt (exported as often as the best) carries its own fitted temperature; a fit that
    restores it trains at 1.0, as the run it continues did."""
    import torch

    from pedstate.training.module import MotionStateModule

    last = torch.load(run / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=True)
    t = float(last["state_dict"]["net.temperature"])
    if Path(metrics["best_checkpoint"]).name != "last.ckpt":
        assert t == pytest.approx(metrics["calibration"]["last_checkpoint_temperature"]) and t != 1.0

    from types import SimpleNamespace

    from lightning.pytorch.trainer.states import TrainerFn

    module = object.__new__(MotionStateModule)  # only its checkpoint hook runs: no network needed
    module.__dict__["_trainer"] = SimpleNamespace(state=SimpleNamespace(fn=TrainerFn.FITTING))
    module.on_load_checkpoint(last)
    assert float(last["state_dict"]["net.temperature"]) == 1.0
