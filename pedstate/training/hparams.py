"""The HPARAMS tab's records of a run, through TensorBoard's hparams API (``summary_v2``, which
needs no TensorFlow): the experiment (its columns and metrics), a session's start and its end,
each a ``Summary`` written into the run's event file.

Example:
    >>> exp = experiment_summary({"seed": 0, "model.rnn": "gru", "loader.flip": True}, ["model.rnn"],
    ...                          metrics={"z_results/test/auroc": "test/auroc"})
    >>> info = metadata.parse_experiment_plugin_data(exp.value[0].metadata.plugin_data.content)
    >>> [(h.name, api_pb2.DataType.Name(h.type)[10:], h.differs) for h in info.hparam_infos]
    [('seed', 'FLOAT64', False), ('model.rnn', 'STRING', True), ('loader.flip', 'BOOL', False)]
    >>> [(m.name.tag, m.display_name) for m in info.metric_infos]
    [('z_results/test/auroc', 'test/auroc')]
"""

from __future__ import annotations

import random
import time

from tensorboard.compat.proto.summary_pb2 import Summary
from tensorboard.plugins.hparams import api_pb2, metadata, plugin_data_pb2
from tensorboard.plugins.hparams import summary_v2 as hp

# A column's type by its value's; any other is a number.
TYPES = {bool: api_pb2.DATA_TYPE_BOOL, str: api_pb2.DATA_TYPE_STRING}


class Column(hp.Domain):
    """A hyperparameter's column: its type and whether it differs between the runs compared
    (TensorBoard lists those first), with no values or bounds listed, so the tab's filter takes
    whatever the runs hold."""

    def __init__(self, dtype: type, differs: bool = False):
        self._dtype, self.differs = dtype, differs

    @property
    def dtype(self):
        return self._dtype

    def sample_uniform(self, rng=random):
        raise TypeError("a column lists no values to sample from")

    def update_hparam_info(self, hparam_info) -> None:
        hparam_info.type = TYPES.get(self._dtype, api_pb2.DATA_TYPE_FLOAT64)
        hparam_info.differs = self.differs


def experiment_summary(params: dict, differing, metrics: dict[str, str]) -> Summary:
    """The experiment: a column per key of ``params`` (in their order), those in ``differing``
    marked as differing, and ``metrics`` ({scalar tag: name shown}) as the metric columns."""
    differing = set(differing)
    return hp.hparams_config_pb(
        hparams=[hp.HParam(k, Column(type(v), differs=k in differing)) for k, v in params.items()],
        metrics=[hp.Metric(tag, display_name=shown) for tag, shown in metrics.items()])


def session_start_summary(params: dict, name: str | None) -> Summary:
    """A session's start: its settings, its row named ``name``."""
    return hp.hparams_pb(params, trial_id=name, start_time_secs=time.time())


def session_end_summary(status: int = api_pb2.STATUS_SUCCESS) -> Summary:
    """A session's end (the v1 API's ``session_end_pb``, whose module imports TensorFlow;
    ``summary_v2`` writes no end), from the plugin's own metadata."""
    data = plugin_data_pb2.HParamsPluginData(
        session_end_info=plugin_data_pb2.SessionEndInfo(status=status, end_time_secs=time.time()))
    return Summary(value=[Summary.Value(tag=metadata.SESSION_END_INFO_TAG, tensor=metadata.NULL_TENSOR,
                                        metadata=metadata.create_summary_metadata(data))])


def add_summary(writer, summary: Summary, step: int = 0) -> None:
    """Write ``summary`` into the event file of ``writer`` (a SummaryWriter), through its public
    ``file_writer``; where the writer was closed (Lightning closes its own after fit and after
    test), through a FileWriter of its own into the same log directory."""
    from torch.utils.tensorboard.writer import FileWriter

    if writer.file_writer is not None:
        writer.file_writer.add_summary(summary, step)
        return
    file_writer = FileWriter(writer.log_dir)
    try:
        file_writer.add_summary(summary, step)
    finally:
        file_writer.close()
