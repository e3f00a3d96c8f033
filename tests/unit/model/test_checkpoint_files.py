"""A file that torch loads safely but that is no checkpoint (a pickled list, a tensor, odd
hyper_parameters) is an InputError naming it, never a traceback."""

from __future__ import annotations

import pytest
import torch

from pedstate.errors import InputError
from pedstate.model.checkpoint import load_checkpoint


@pytest.mark.parametrize("content,says", [
    ([1, 2, 3], "holds a list, not a checkpoint"),
    ([{"state_dict": {}}], "holds a list, not a checkpoint"),
    (torch.zeros(3), "holds a Tensor, not a checkpoint"),
    (7, "holds a int, not a checkpoint"),
    ({"hyper_parameters": [1, 2], "state_dict": {}}, "no network/feature configuration"),
    ({"hyper_parameters": {"net": 3, "features": {}}, "state_dict": {}}, "no network/feature configuration"),
    ({"hyper_parameters": {"net": {"hidden_size": 8}, "features": {}}, "state_dict": {}}, "not a network/feature"),
])
def test_no_checkpoint_is_named(tmp_path, content, says):
    path = tmp_path / "odd.ckpt"
    torch.save(content, path)
    with pytest.raises(InputError, match=says) as err:
        load_checkpoint(path)
    assert err.value.path == str(path)
