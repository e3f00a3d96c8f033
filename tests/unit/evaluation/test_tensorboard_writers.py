"""The one factory of SummaryWriters, from writers and from Lightning loggers."""

from __future__ import annotations

import pytest

pytest.importorskip("tensorboard")
from lightning.pytorch.loggers import CSVLogger, TensorBoardLogger  # noqa: E402
from lightning.pytorch.utilities import rank_zero_only  # noqa: E402
from torch.utils.tensorboard import SummaryWriter  # noqa: E402

from pedstate.evaluation.tensorboard import summary_writers  # noqa: E402


def test_writers_as_they_are_loggers_by_their_writer_other_loggers_left_out(tmp_path):
    writer, logger = SummaryWriter(str(tmp_path / "w")), TensorBoardLogger(str(tmp_path), name="tb")
    assert summary_writers([writer, CSVLogger(str(tmp_path)), logger]) == [writer, logger.experiment]
    writer.close()


def test_no_logger_off_rank_zero(tmp_path, monkeypatch):
    logger = TensorBoardLogger(str(tmp_path), name="tb")
    monkeypatch.setattr(rank_zero_only, "rank", 1)
    assert summary_writers([logger]) == []
    assert not (tmp_path / "tb").exists()  # its writer was never made
