"""The PPO actor-critic (paper Table 2: 128 × 128, orthogonal init, gain 0.01 actor / 1 critic).

The policy outputs a Gaussian over a normalised action ``a ∈ R^4``; :func:`to_command` clips it
to [-1, 1] and maps the last component to throttle ∈ [0, 1]. The same mapping is used in
training (:mod:`bvr_nodes.training.env`) and by the actor node.

Saved actors are plain ``state_dict`` files (``torch.save``), loaded with ``weights_only=True``;
a JSON metadata file with the same stem says how the model was made.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
import torch
from torch import nn
from torch.distributions import Normal

from bvr_nodes.core.common.config import cut, shown
from bvr_nodes.core.flight.aircraft import AGENT_DT_S, Command
from bvr_nodes.core.flight.observation import (
    DH_SCALE_M,
    OBS_DIM,
    heading_error_rad,
    observation,
)

ACT_DIM = 4


def _layer(inp: int, out: int, gain: float) -> nn.Linear:
    layer = nn.Linear(inp, out)
    nn.init.orthogonal_(layer.weight, gain)
    nn.init.zeros_(layer.bias)
    return layer


class ActorCritic(nn.Module):
    """Separate actor and critic MLPs with tanh activations and a state-independent log-std."""

    def __init__(self, obs_dim: int = OBS_DIM, act_dim: int = ACT_DIM, hidden: int = 128,
                 init_logstd: float = 0.0) -> None:
        super().__init__()
        g = float(np.sqrt(2.0))
        self.critic = nn.Sequential(
            _layer(obs_dim, hidden, g), nn.Tanh(), _layer(hidden, hidden, g), nn.Tanh(),
            _layer(hidden, 1, 1.0))
        self.actor_mean = nn.Sequential(
            _layer(obs_dim, hidden, g), nn.Tanh(), _layer(hidden, hidden, g), nn.Tanh(),
            _layer(hidden, act_dim, 0.01))
        self.actor_logstd = nn.Parameter(torch.full((1, act_dim), float(init_logstd)))

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(obs).squeeze(-1)

    def action_and_value(self, obs: torch.Tensor, action: torch.Tensor | None = None):
        """Sample (or score) an action: returns action, log-prob, entropy, value."""
        mean = self.actor_mean(obs)
        dist = Normal(mean, self.actor_logstd.expand_as(mean).exp())
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action).sum(-1), dist.entropy().sum(-1), self.value(obs)

    @torch.no_grad()
    def act_deterministic(self, obs: np.ndarray) -> np.ndarray:
        """Mean action for one observation (float32 array of :data:`OBS_DIM`)."""
        return self.actor_mean(torch.as_tensor(obs, dtype=torch.float32)).numpy()


def to_command(action: np.ndarray) -> Command:
    """Normalised policy action → :class:`Command` (clip to [-1, 1]; throttle = (a₃ + 1) / 2)."""
    # Plain floats, from one tolist (not four numpy scalars): np.clip on a 4-vector costs more
    # than the rest of the env's step overhead. min/max keep a NaN as NaN (max(nan, -1) is nan),
    # as np.clip does.
    ail, ele, rud, thr = action.tolist() if isinstance(action, np.ndarray) else map(float, action)
    return Command(min(max(ail, -1.0), 1.0), min(max(ele, -1.0), 1.0), min(max(rud, -1.0), 1.0),
                   (min(max(thr, -1.0), 1.0) + 1.0) / 2.0)


class ModelLoadError(RuntimeError):
    """An actor file is missing, corrupt or does not match the network."""


def metadata_path(model_path: str | os.PathLike) -> str:
    return os.path.splitext(os.fspath(model_path))[0] + ".json"


def save_actor(model: ActorCritic, path: str | os.PathLike, metadata: dict) -> None:
    """Save ``state_dict`` + metadata JSON (``hidden`` recorded so loading rebuilds the net)."""
    torch.save(model.state_dict(), path)
    meta = {"hidden": model.actor_mean[0].out_features, **metadata}
    with open(metadata_path(path), "w", encoding="utf-8") as fh:
        json.dump(meta, fh, indent=2, sort_keys=True)


#: Widest hidden layer a metadata file may ask for. The shipped actors use 128; 4096 already
#: means two 4096 x 4096 layers per MLP (~270 MB of float32); a typo such as 200000 would
#: otherwise try to allocate ~160 GB before the weights are even looked at.
MAX_HIDDEN = 4096


def _read_hidden(meta_file: str) -> int:
    """``hidden`` of an actor's metadata JSON (128 if it has none), validated: the network is
    built from it before the weights are read, so a bad value must fail here, naming it."""
    try:
        with open(meta_file, encoding="utf-8") as fh:
            meta = json.load(fh)
    except (ValueError, OSError, RecursionError) as exc:
        raise ModelLoadError(f"actor metadata {meta_file} is unreadable: "
                             f"{cut(str(exc))}") from None
    if not isinstance(meta, dict):
        raise ModelLoadError(f"actor metadata {meta_file}: expected a JSON object, got "
                             f"{type(meta).__name__}")
    hidden = meta.get("hidden", 128)
    if isinstance(hidden, bool) or not isinstance(hidden, int) or not 1 <= hidden <= MAX_HIDDEN:
        raise ModelLoadError(f"actor metadata {meta_file}: hidden = {shown(hidden)} is not an "
                             f"integer in 1..{MAX_HIDDEN}")
    return hidden


def _expected_shapes(hidden: int) -> dict[str, tuple[int, ...]]:
    """Parameter name -> shape of :class:`ActorCritic` with ``hidden`` units, without building it
    (building allocates and orthogonally initialises every layer)."""
    shapes: dict[str, tuple[int, ...]] = {}
    for net, out in (("critic", 1), ("actor_mean", ACT_DIM)):
        for i, (n_in, n_out) in zip((0, 2, 4), ((OBS_DIM, hidden), (hidden, hidden),
                                               (hidden, out))):
            shapes[f"{net}.{i}.weight"] = (n_out, n_in)
            shapes[f"{net}.{i}.bias"] = (n_out,)
    shapes["actor_logstd"] = (1, ACT_DIM)
    return shapes


def _check_state(state: dict, hidden: int, path: str) -> None:
    """Names, types, shapes and finiteness of a loaded ``state_dict``, each failure naming the
    file and the entry: cheaper and clearer than what ``load_state_dict`` reports."""
    net = f"{OBS_DIM}-input, {hidden}x{hidden} actor-critic"
    expected = _expected_shapes(hidden)
    missing = [k for k in expected if k not in state]
    unexpected = [k for k in state if k not in expected]
    if missing or unexpected:
        detail = "; ".join(part for part in (
            f"missing {', '.join(missing[:3])}" if missing else "",
            f"unexpected {', '.join(shown(k, 40) for k in unexpected[:3])}" if unexpected else "")
            if part)
        raise ModelLoadError(f"actor model {path} does not match the {net}: {detail}")
    for name, shape in expected.items():
        tensor = state[name]
        if not isinstance(tensor, torch.Tensor) or not tensor.is_floating_point():
            kind = (f"a {tensor.dtype} tensor" if isinstance(tensor, torch.Tensor)
                    else f"of type {type(tensor).__name__}")
            raise ModelLoadError(f"actor model {path}: {name} is {kind}, not float weights")
        if tuple(tensor.shape) != shape:
            raise ModelLoadError(f"actor model {path} does not match the {net}: {name} has "
                                 f"shape {tuple(tensor.shape)}, expected {shape} for "
                                 f"hidden = {hidden}")
        if not torch.isfinite(tensor).all():
            raise ModelLoadError(f"actor model {path} has non-finite weights in {name}")


def load_actor(path: str | os.PathLike) -> ActorCritic:
    """Load a saved actor with ``weights_only=True``; clear errors for every failure mode.

    Everything is checked before the network is built: the metadata's ``hidden`` (so a bad
    value cannot allocate gigabytes) and every tensor's name, type and shape.
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ModelLoadError(f"actor model file not found: {path}")
    meta_file = metadata_path(path)
    hidden = _read_hidden(meta_file) if os.path.isfile(meta_file) else 128
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for a damaged file
        raise ModelLoadError(f"actor model {path} is corrupt or not a torch state_dict: "
                             f"{cut(str(exc), 160)}") from exc
    if not isinstance(state, dict):
        raise ModelLoadError(f"actor model {path} holds a {type(state).__name__}, not a state_dict")
    _check_state(state, hidden, path)
    model = ActorCritic(hidden=hidden)
    try:
        model.load_state_dict(state)
    except RuntimeError as exc:  # not expected after _check_state; kept as a safety net
        raise ModelLoadError(f"actor model {path} does not match the {OBS_DIM}-input, "
                             f"{hidden}x{hidden} actor-critic: {cut(str(exc), 160)}") from None
    model.eval()
    return model


def actor_dh_scale_m(path: str | os.PathLike) -> float:
    """The altitude-error scale an actor file was trained with (its metadata's
    ``env.dh_scale_m``; :data:`~bvr_nodes.core.flight.observation.DH_SCALE_M` for older actors)."""
    meta_file = metadata_path(path)
    if not os.path.isfile(meta_file):
        return DH_SCALE_M
    try:
        with open(meta_file, encoding="utf-8") as fh:
            value = (json.load(fh).get("env") or {}).get("dh_scale_m", DH_SCALE_M)
        value = float(value)
    except (ValueError, TypeError, OSError, AttributeError) as exc:
        raise ModelLoadError(f"actor metadata {meta_file}: bad env.dh_scale_m ({exc})") from exc
    if not (math.isfinite(value) and value > 0.0):
        raise ModelLoadError(f"actor metadata {meta_file}: env.dh_scale_m must be > 0, "
                             f"got {value}")
    return value


#: The heading trim of :class:`ActorController` (an integral term on the heading setpoint).
#: Why: every trained actor is, in effect, a proportional heading controller: it settles on a
#: constant heading with an offset that depends on the flight condition (the shipped actor at
#: 300 m/s: -1.8° at 4 km, +2.9° at 7 km, +4.7° at 9 km, the same for every heading; the
#: observation and the setpoint path carry no bias, training sees the same offset). The trim
#: integrates the heading error with time constant ``HEADING_TRIM_TIME_S`` while the aircraft
#: is within ``HEADING_TRIM_WINDOW_RAD`` of its setpoint (never in a turn: no wind-up), clamped
#: to ``HEADING_TRIM_MAX_RAD``, and adds it to the heading the network is asked to fly.
HEADING_TRIM_TIME_S = 6.0
HEADING_TRIM_WINDOW_RAD = math.radians(10.0)
HEADING_TRIM_MAX_RAD = math.radians(10.0)
#: The trim integrates only while the setpoint holds still (it moved less than this since the
#: last step): a bearing that swings (a waypoint close ahead, a pursuit) is tracking, not
#: holding, and integrating its lag would overshoot it.
HEADING_TRIM_STEADY_RAD = math.radians(0.05)


class ActorController:
    """The trained actor as a controller: state + setpoint → :class:`Command` (deterministic).

    Stateful through its heading trim (:data:`HEADING_TRIM_TIME_S`): call :meth:`act` once per
    agent step (:data:`~bvr_nodes.core.flight.aircraft.AGENT_DT_S`), :meth:`reset` at a new
    flight; ``heading_trim=False`` flies the network alone.

    This is what the actor node, the runner and the evaluation call; it builds the observation
    with :func:`bvr_nodes.core.flight.observation.observation`, the function training used.

    The mean action is computed with numpy on a float32 copy of ``model.actor_mean``'s layers
    (taken at construction): the same layers and operations as
    :meth:`ActorCritic.act_deterministic`, equal to it within float32 rounding (≤ 1e-5,
    tested), in ~10 µs instead of torch's ~45 µs per call (one observation at a time, where
    torch's per-call dispatch dominates; about a tenth of an in-process engagement step).
    """

    def __init__(self, model: ActorCritic, dh_scale_m: float = DH_SCALE_M,
                 heading_trim: bool = True) -> None:
        self.model = model
        self.dh_scale_m = float(dh_scale_m)
        self.heading_trim = heading_trim
        self.trim_rad = 0.0
        self._last_setpoint_rad: float | None = None
        self._layers: list[tuple[np.ndarray, np.ndarray] | None] = []
        for layer in model.actor_mean:
            if isinstance(layer, nn.Linear):
                self._layers.append((layer.weight.detach().numpy().astype(np.float32),
                                     layer.bias.detach().numpy().astype(np.float32)))
            elif isinstance(layer, nn.Tanh):
                self._layers.append(None)
            else:
                raise TypeError(f"actor_mean: no numpy form for {type(layer).__name__}")

    def mean_action(self, obs: np.ndarray) -> np.ndarray:
        """The actor's mean action for one observation (float32, :data:`OBS_DIM`)."""
        x = np.asarray(obs, dtype=np.float32)
        for layer in self._layers:
            x = np.tanh(x) if layer is None else layer[0] @ x + layer[1]
        return x

    @classmethod
    def from_file(cls, path: str | os.PathLike, heading_trim: bool = True) -> ActorController:
        return cls(load_actor(path), actor_dh_scale_m(path), heading_trim)

    def reset(self) -> None:
        """A new flight: the heading trim starts from zero."""
        self.trim_rad = 0.0
        self._last_setpoint_rad = None

    def act(self, state, heading_rad: float, altitude_m: float, speed_mps: float,
            row: float = 0.5) -> Command:
        if self.heading_trim:
            error = heading_error_rad(heading_rad, state.heading_rad)
            last, self._last_setpoint_rad = self._last_setpoint_rad, heading_rad
            steady = last is not None and \
                abs(heading_error_rad(heading_rad, last)) <= HEADING_TRIM_STEADY_RAD
            if steady and abs(error) < HEADING_TRIM_WINDOW_RAD:
                self.trim_rad = min(max(self.trim_rad + error * AGENT_DT_S / HEADING_TRIM_TIME_S,
                                        -HEADING_TRIM_MAX_RAD), HEADING_TRIM_MAX_RAD)
            heading_rad += self.trim_rad  # observation() wraps the error
        obs = observation(state, heading_rad, altitude_m, speed_mps, row, self.dh_scale_m)
        return to_command(self.mean_action(obs))
