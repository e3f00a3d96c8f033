"""The HPARAMS records (pedstate.training.hparams) as TensorBoard's reader and hparams plugin read them."""

from __future__ import annotations

import pytest

pytest.importorskip("tensorboard")
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: E402
from tensorboard.plugins.hparams import api_pb2, metadata  # noqa: E402
from torch.utils.tensorboard import SummaryWriter  # noqa: E402

from pedstate.training.hparams import (  # noqa: E402
    add_summary, experiment_summary, session_end_summary, session_start_summary)

PARAMS = {"overrides": "model.dropout=0.3", "model.dropout": 0.3, "seed": 0, "loader.flip": True, "model.rnn": "gru"}


def read(log_dir) -> dict:
    return EventAccumulator(str(log_dir)).Reload().PluginTagToContent(metadata.PLUGIN_NAME)


@pytest.mark.parametrize("closed", [False, True], ids=["open", "closed"])
def test_experiment_start_and_end_read_back(tmp_path, closed):
    writer = SummaryWriter(str(tmp_path))
    metrics = {"z_results/test/auroc": "test/auroc"}
    add_summary(writer, experiment_summary(PARAMS, ["overrides", "model.dropout"], metrics))
    add_summary(writer, session_start_summary(PARAMS, "run-1"))
    if closed:  # as Lightning leaves its writer after the test
        writer.close()
    add_summary(writer, session_end_summary(), step=5)
    writer.close()
    content = read(tmp_path)
    experiment = metadata.parse_experiment_plugin_data(content[metadata.EXPERIMENT_TAG])
    info = {h.name: h for h in experiment.hparam_infos}
    assert [h.name for h in experiment.hparam_infos] == list(PARAMS)
    assert {k for k, h in info.items() if h.differs} == {"overrides", "model.dropout"}
    assert info["loader.flip"].type == api_pb2.DATA_TYPE_BOOL and info["model.rnn"].type == api_pb2.DATA_TYPE_STRING
    assert info["seed"].type == info["model.dropout"].type == api_pb2.DATA_TYPE_FLOAT64
    assert not any(h.HasField("domain_discrete") or h.HasField("domain_interval") for h in info.values())
    assert [(m.name.tag, m.display_name) for m in experiment.metric_infos] == [("z_results/test/auroc", "test/auroc")]
    start = metadata.parse_session_start_info_plugin_data(content[metadata.SESSION_START_INFO_TAG])
    assert start.group_name == "run-1" and start.hparams["loader.flip"].bool_value is True
    end = metadata.parse_session_end_info_plugin_data(content[metadata.SESSION_END_INFO_TAG])
    assert end.status == api_pb2.STATUS_SUCCESS and end.end_time_secs >= start.start_time_secs
