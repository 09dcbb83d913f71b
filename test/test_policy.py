"""Actor files: weights_only loading, clear errors for corrupt and mismatched files."""

import numpy as np
import pytest
import torch

from bvr_nodes.core.flight.policy import (
    ActorCritic,
    ModelLoadError,
    load_actor,
    save_actor,
    to_command,
)

pytestmark = pytest.mark.unit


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


def test_controller_numpy_forward_matches_torch():
    """ActorController's numpy forward is the torch actor's mean within float32 rounding, on
    the shipped actor and on observations well outside the training range."""
    from bvr_nodes.core.flight.policy import ActorController
    from bvr_nodes.models import default_actor_path

    model = load_actor(default_actor_path())
    ctrl = ActorController(model)
    obs = np.random.default_rng(0).normal(0.0, 2.0, size=(500, 13)).astype(np.float32)
    for o in obs:
        np.testing.assert_allclose(ctrl.mean_action(o), model.act_deterministic(o),
                                   rtol=0.0, atol=1e-5)
    with torch.no_grad():  # the weights are copied once: later training does not leak in
        model.actor_mean[0].bias += 1.0
    assert not np.allclose(ctrl.mean_action(obs[0]), model.act_deterministic(obs[0]))
    assert np.isnan(ctrl.mean_action(np.full(13, np.nan, np.float32))).all()


def test_controller_rejects_an_unknown_layer():
    from bvr_nodes.core.flight.policy import ActorController

    model = ActorCritic()
    model.actor_mean[1] = torch.nn.ReLU()
    with pytest.raises(TypeError, match="ReLU"):
        ActorController(model)


def test_an_actor_flies_with_the_altitude_scale_it_was_trained_with(tmp_path) -> None:
    from bvr_nodes.core.flight.observation import observation
    from bvr_nodes.core.flight.policy import ActorController, ActorCritic, save_actor

    model = ActorCritic()
    old, new = tmp_path / "old.pt", tmp_path / "new.pt"
    save_actor(model, old, {})
    save_actor(model, new, {"env": {"dh_scale_m": 250.0}})
    assert ActorController.from_file(old).dh_scale_m == 1000.0
    ctrl = ActorController.from_file(new)
    assert ctrl.dh_scale_m == 250.0
    import math

    from bvr_nodes.core.flight.aircraft import AircraftState
    s = AircraftState(0.0, 0.5, 2.0, 0.0, 0.0, 6000.0, 6000.0, 0.0, 0.0, 0.0, 250.0, 0.0, 0.0,
                      0.0, 250.0, 0.0, 0.0, 0.0, 0.0, 250.0, 0.8, 1.0, 0.03)
    assert math.isclose(observation(s, 0.0, 6100.0, 250.0, 0.5, 250.0)[0], 0.4, rel_tol=1e-6)
