from __future__ import annotations

import pytest
import torch

from humanise.body.smplx_backend import SmplxBody
from tests.body.smpl_fixture import write_smplx_fixture


@pytest.fixture(scope="session")
def smplx_fixture_model(tmp_path_factory):
    path = write_smplx_fixture(tmp_path_factory.mktemp("smplx") / "SMPLX_NEUTRAL.npz")
    return SmplxBody(model_path=path, dtype=torch.float32)


@pytest.fixture(params=["anny", "smplx-fixture"])
def any_model(request, anny_model, smplx_fixture_model):
    return anny_model if request.param == "anny" else smplx_fixture_model
