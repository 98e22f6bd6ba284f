"""The optional SMPL-X backend: clear errors without model files, and the model-file path."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from humanise.body.smplx_backend import Y_UP_TO_Z_UP, SmplxBody, find_model_file
from humanise.errors import UserError
from tests.body.smpl_fixture import write_smplx_fixture


def test_missing_model_files_say_where_to_put_them(tmp_path, monkeypatch):
    monkeypatch.delenv("HUMANISE_SMPLX_DIR", raising=False)
    with pytest.raises(UserError, match="HUMANISE_SMPLX_DIR"):
        find_model_file()
    monkeypatch.setenv("HUMANISE_SMPLX_DIR", str(tmp_path))
    with pytest.raises(UserError, match="SMPLX_NEUTRAL.npz") as error:
        find_model_file()
    assert "\n" not in str(error.value) and str(tmp_path) in str(error.value)


def test_pickled_model_files_are_refused(tmp_path, monkeypatch):
    (tmp_path / "SMPLX_NEUTRAL.pkl").write_bytes(b"\x80\x04not really a pickle")
    monkeypatch.setenv("HUMANISE_SMPLX_DIR", str(tmp_path))
    with pytest.raises(UserError, match="never unpickle"):
        find_model_file()


def test_malformed_model_file_is_a_user_error(tmp_path):
    bad = tmp_path / "SMPLX_NEUTRAL.npz"
    np.savez(bad, v_template=np.zeros((4, 3)))
    with pytest.raises(UserError, match="missing"):
        SmplxBody(model_path=bad)
    bad.write_bytes(b"truncated")
    with pytest.raises(UserError, match="cannot read"):
        SmplxBody(model_path=bad)


def test_model_file_found_in_smplx_subfolder(tmp_path, monkeypatch):
    (tmp_path / "smplx").mkdir()
    path = write_smplx_fixture(tmp_path / "smplx" / "SMPLX_NEUTRAL.npz")
    monkeypatch.setenv("HUMANISE_SMPLX_DIR", str(tmp_path))
    assert find_model_file() == path


def test_y_up_files_become_z_up_facing_minus_y(smplx_fixture_model, tmp_path):
    raw = np.load(write_smplx_fixture(tmp_path / "m.npz"))
    rest = smplx_fixture_model.rest_joints()[0].double().numpy()
    expected = raw["J_regressor"] @ raw["v_template"] @ Y_UP_TO_Z_UP.T
    np.testing.assert_allclose(rest, expected[:22], atol=1e-5)
    # SMPL's +z (forward) becomes -y, its +y (up) becomes +z
    np.testing.assert_allclose(Y_UP_TO_Z_UP @ [0, 0, 1], [0, -1, 0])
    np.testing.assert_allclose(Y_UP_TO_Z_UP @ [0, 1, 0], [0, 0, 1])


def test_rigid_boxes_follow_their_joint(smplx_fixture_model):
    """In the fixture every box is skinned to one joint: with pose blend shapes at zero
    (rest pose) each box's centre sits on its joint, in any global placement."""
    model = smplx_fixture_model
    shift = torch.tensor([[0.5, 1.0, 0.0]])
    out = model.forward(shift, torch.tensor([[0.0, 0.0, 1.0]]), torch.zeros(1, 21, 3))
    centres = out.vertices[0].reshape(-1, 8, 3).mean(1)
    torch.testing.assert_close(centres[:22], out.joints[0], atol=1e-3, rtol=0)
