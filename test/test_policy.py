"""Actor files: weights_only loading, clear errors for corrupt and mismatched files."""

import numpy as np
import pytest
import torch

from bvr_nodes.core.policy import ActorCritic, ModelLoadError, load_actor, save_actor, to_command


def test_save_load_round_trip_acts_identically(tmp_path):
    model = ActorCritic()
    path = tmp_path / "a.pt"
    save_actor(model, path, {"note": "test"})
    loaded = load_actor(path)
    obs = np.linspace(-1, 1, 13).astype(np.float32)
    np.testing.assert_array_equal(model.act_deterministic(obs), loaded.act_deterministic(obs))


def test_corrupt_file_fails_clearly(tmp_path):
    path = tmp_path / "bad.pt"
    path.write_bytes(b"this is not a torch file")
    with pytest.raises(ModelLoadError, match="corrupt"):
        load_actor(path)


def test_missing_file_fails_clearly(tmp_path):
    with pytest.raises(ModelLoadError, match="not found"):
        load_actor(tmp_path / "none.pt")


def test_mismatched_network_fails_clearly(tmp_path):
    path = tmp_path / "small.pt"
    torch.save(ActorCritic(hidden=16).state_dict(), path)  # no metadata: assumed 128
    with pytest.raises(ModelLoadError, match="does not match"):
        load_actor(path)


def test_non_finite_weights_rejected(tmp_path):
    model = ActorCritic()
    with torch.no_grad():
        model.actor_mean[0].weight[0, 0] = float("nan")
    path = tmp_path / "nan.pt"
    save_actor(model, path, {})
    with pytest.raises(ModelLoadError, match="non-finite"):
        load_actor(path)


def test_to_command_maps_and_clips():
    c = to_command(np.array([2.0, -3.0, 0.5, -1.0]))
    assert (c.aileron, c.elevator, c.rudder, c.throttle) == (1.0, -1.0, 0.5, 0.0)
    assert to_command(np.array([0, 0, 0, 1.0])).throttle == 1.0
