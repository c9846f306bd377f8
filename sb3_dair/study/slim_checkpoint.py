"""The slim checkpoint of an unfinished run: what training needs to go on, without the replay buffer, in one small file
that is committed with the run's results, so that a run survives a change of machine.

``<run folder>/resume.ckpt`` is a zip archive (replaced atomically at every checkpoint of the run) of two members:

``state.json``
    the run state (learning curve so far, stage, resumes, train seconds, settings, ...), the counters
    (``num_timesteps``, ``n_updates``, ``episode_num``, the stage's ``learning_starts``) and the states of the random
    generators of numpy, Python's ``random``, the envs and the action space (JSON: ``unzip -p resume.ckpt
    state.json`` shows it)
``tensors.pt``
    ``torch.save`` of plain dicts of tensors (LZMA-compressed): the policy's weights, the optimisers' states with
    their moments in bfloat16, the learned temperatures and torch's CPU generator state (a CUDA generator's is not
    kept: the noise of a run on a GPU goes on from another stream after a warm resume); read with
    ``torch.load(weights_only=True)``, so nothing in the file is ever run as code

Two things are left out to keep it small (a 64-d DAIR model: ~1.2 MB instead of the 2.8 MB of its ``model.zip``):

- the **target networks**: each is rebuilt as a copy of its online network, as SB3 builds it. A Polyak average with
  ``tau`` trails its network by about ``1 / tau`` updates (20 at the CPU preset's 0.05), nothing beside the empty
  replay buffer that a warm resume starts with; storing it would take a third of the file;
- the **precision of the optimiser moments**: Adam's first and second moments are stored as bfloat16 (float32's
  range, 8 bits of mantissa: a relative error below 0.4 %). Not float16: most second moments of a trained network
  are below float16's smallest value (6e-8) and would become 0, and Adam's step ``m / (sqrt(v) + eps)`` would then
  blow up to ``m / 1e-8``.

:func:`load_slim_checkpoint` loads such a file into a model built afresh from the study settings (see
:func:`sb3_dair.study.run.execute_run` for the warm resume around it).
"""

from __future__ import annotations

import io
import json
import pickle
import random
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_dair.study.checkpoint import atomic_write_bytes, json_text

SLIM_FILE = "resume.ckpt"
FORMAT, VERSION = "sb3_dair.study slim checkpoint", 1
STATE_MEMBER, TENSORS_MEMBER = "state.json", "tensors.pt"
#: dtype of the optimisers' moments in the file (see the module docstring for why not float16)
MOMENT_DTYPE = th.bfloat16
#: the bit generators an env's or action space's ``np_random`` may use, by the name their state records
BIT_GENERATORS = {cls.__name__: cls for cls in (np.random.PCG64, np.random.PCG64DXSM, np.random.MT19937,
                                                np.random.Philox, np.random.SFC64)}  # fmt: skip
#: a fixed time stamp for the archive's members, so that equal checkpoints are equal files
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


def target_networks(model: BaseAlgorithm) -> list[str]:
    """The policy's target networks (``critic_target``, MADDPG's ``actor_target``): each has an online twin."""
    names = [name for name, _ in model.policy.named_children()]
    return [name for name in names if name.endswith("_target") and name.removesuffix("_target") in names]


def save_slim_checkpoint(model: BaseAlgorithm, path: str | Path, state: dict[str, Any]) -> int:
    """Write the slim checkpoint of ``model`` and the run ``state`` to ``path`` (atomically); returns its size in
    bytes."""
    state_names, variables = model._get_torch_save_params()
    targets = tuple(f"{name}." for name in target_networks(model))
    tensors = {
        "policy": {key: value for key, value in model.policy.state_dict().items() if not key.startswith(targets)},
        "optimizers": {
            name: _compact(_attribute(model, name).state_dict()) for name in state_names if name != "policy"
        },
        "variables": {name: _attribute(model, name).detach().clone() for name in variables},
        "torch_rng": th.get_rng_state(),
    }
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "algorithm": type(model).__name__,
        "num_timesteps": int(model.num_timesteps),
        "n_updates": int(model._n_updates),
        "episode_num": int(model._episode_num),
        "learning_starts": int(model.learning_starts),  # type: ignore[attr-defined]  # a later stage's is its own
        "rebuilt_target_networks": target_networks(model),
        "rng": _rng_states(model),
        "state": {**state, "num_timesteps": int(model.num_timesteps)},
    }
    tensor_bytes = io.BytesIO()
    th.save(tensors, tensor_bytes)
    archive = io.BytesIO()
    with zipfile.ZipFile(archive, "w") as file:
        file.writestr(zipfile.ZipInfo(STATE_MEMBER, _ZIP_TIME), json_text(meta), compress_type=zipfile.ZIP_DEFLATED)
        file.writestr(zipfile.ZipInfo(TENSORS_MEMBER, _ZIP_TIME), tensor_bytes.getvalue(), zipfile.ZIP_LZMA)
    atomic_write_bytes(path, archive.getvalue())
    return archive.tell()


def read_slim_state(path: str | Path) -> dict[str, Any] | None:
    """The run state recorded in the slim checkpoint at ``path`` (with ``num_timesteps``, as
    :func:`~sb3_dair.study.checkpoint.read_checkpoint` returns it), or ``None`` without one.

    :raises ValueError: for a file that is not a slim checkpoint of this format
    """
    path = Path(path)
    if not path.is_file():
        return None
    return _read_meta(path)["state"]


def load_slim_checkpoint(model: BaseAlgorithm, path: str | Path) -> dict[str, Any]:
    """Load the slim checkpoint at ``path`` into ``model``, a model built from the same settings: weights (target
    networks copied from their online networks), optimiser states, temperatures, counters and random generators
    (the envs' ones included: the envs are reset once here, to use up the seeds they were built with, and begin
    their episodes with the recorded generators on ``learn``). The replay buffer stays as it is (empty).

    :return: the run state recorded in it
    :raises ValueError: for a file that is not a slim checkpoint, or whose weights do not fit ``model``
    """
    path = Path(path)
    meta = _read_meta(path)
    if meta["algorithm"] != type(model).__name__:
        raise ValueError(f"{path} is a checkpoint of a {meta['algorithm']} model, not of a {type(model).__name__}")
    with zipfile.ZipFile(path) as file:
        data = file.read(TENSORS_MEMBER)
    try:
        tensors = th.load(io.BytesIO(data), map_location=model.device, weights_only=True)
        _load_weights(model, tensors)
    except (pickle.UnpicklingError, RuntimeError, KeyError, ValueError) as error:  # refused objects, shapes, keys
        raise ValueError(f"{path}: cannot load it into the model of the study settings: {error}") from error
    model.num_timesteps = meta["num_timesteps"]
    model._n_updates = meta["n_updates"]
    model._episode_num = meta["episode_num"]
    model.learning_starts = meta["learning_starts"]  # type: ignore[attr-defined]
    th.set_rng_state(tensors["torch_rng"].cpu())
    _restore_rng_states(model, meta["rng"])
    return meta["state"]


def _read_meta(path: Path) -> dict[str, Any]:
    try:
        with zipfile.ZipFile(path) as file:
            meta = json.loads(file.read(STATE_MEMBER))
    except (zipfile.BadZipFile, KeyError, ValueError) as error:
        raise ValueError(f"{path} is not a slim checkpoint (a zip archive with {STATE_MEMBER}): {error}") from error
    if not isinstance(meta, dict) or (meta.get("format"), meta.get("version")) != (FORMAT, VERSION):
        found = (meta.get("format"), meta.get("version")) if isinstance(meta, dict) else type(meta).__name__
        raise ValueError(f"{path} is not a slim checkpoint of format {FORMAT!r} version {VERSION} (found {found})")
    return meta


def _attribute(model: BaseAlgorithm, dotted: str) -> Any:
    """``model.actor.optimizer`` for ``"actor.optimizer"``: the names SB3's ``_get_torch_save_params`` gives."""
    value: Any = model
    for part in dotted.split("."):
        value = getattr(value, part)
    return value


def _compact(optimizer_state: dict[str, Any]) -> dict[str, Any]:
    """An optimiser's ``state_dict`` with its per-parameter moments in :data:`MOMENT_DTYPE`; scalars (Adam's
    ``step``) stay as they are. ``Optimizer.load_state_dict`` casts them back to their parameters' dtype."""

    def compact(value: Any) -> Any:
        if th.is_tensor(value) and value.is_floating_point() and value.dim() > 0:
            return value.detach().to(MOMENT_DTYPE)
        return value

    state = {
        index: {key: compact(value) for key, value in entry.items()}
        for index, entry in optimizer_state["state"].items()
    }
    return {**optimizer_state, "state": state}


def _load_weights(model: BaseAlgorithm, tensors: dict[str, Any]) -> None:
    policy = model.policy
    missing, unexpected = policy.load_state_dict(tensors["policy"], strict=False)
    targets = tuple(f"{name}." for name in target_networks(model))
    missing = [key for key in missing if not key.startswith(targets)]
    if missing or unexpected:
        raise ValueError(f"the policy's weights differ: missing {missing}, unexpected {unexpected}")
    for name in target_networks(model):
        getattr(policy, name).load_state_dict(getattr(policy, name.removesuffix("_target")).state_dict())
    state_names, variables = model._get_torch_save_params()
    for name in state_names:
        if name != "policy":
            _attribute(model, name).load_state_dict(tensors["optimizers"][name])
    for name in variables:
        _attribute(model, name).data.copy_(tensors["variables"][name])  # in place: the optimiser holds this tensor


# -- random generators ----------------------------------------------------------------------------------------------


def _rng_states(model: BaseAlgorithm) -> dict[str, Any]:
    """The states of numpy's and Python's global generators, the envs' and the action space's (JSON values)."""
    numpy_state = np.random.get_state(legacy=False)
    version, internal, gauss = random.getstate()
    env = model.get_env()
    return {
        "numpy": {**numpy_state, "state": {**numpy_state["state"], "key": numpy_state["state"]["key"].tolist()}},
        "python": [version, list(internal), gauss],
        "envs": None if env is None else [generator.bit_generator.state for generator in env.get_attr("np_random")],
        "action_space": model.action_space.np_random.bit_generator.state,
    }


def _restore_rng_states(model: BaseAlgorithm, states: dict[str, Any]) -> None:
    numpy_state = states["numpy"]
    key = np.asarray(numpy_state["state"]["key"], dtype=np.uint32)
    np.random.set_state({**numpy_state, "state": {**numpy_state["state"], "key": key}})
    version, internal, gauss = states["python"]
    random.setstate((version, tuple(internal), gauss))
    # gymnasium spaces have no np_random setter: the state goes into the space's own bit generator
    model.action_space.np_random.bit_generator.state = _generator(states["action_space"]).bit_generator.state
    env = model.get_env()
    # The envs' generators only onto as many envs (the single env of a final evaluation keeps its own)
    if env is not None and states["envs"] is not None and len(states["envs"]) == env.num_envs:
        # A VecEnv applies the seeds it was built with at its next reset, which would replace the generators set here.
        env.reset()
        for index, env_state in enumerate(states["envs"]):
            env.set_attr("np_random", _generator(env_state), indices=index)


def _generator(state: dict[str, Any]) -> np.random.Generator:
    """A numpy generator in the recorded ``state``; the bit generator is looked up among :data:`BIT_GENERATORS`."""
    name = state.get("bit_generator")
    if name not in BIT_GENERATORS:
        raise ValueError(f"unknown bit generator {name!r} (known: {sorted(BIT_GENERATORS)})")
    bit_generator = BIT_GENERATORS[name]()
    bit_generator.state = state
    return np.random.Generator(bit_generator)
