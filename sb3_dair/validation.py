"""Checks of the algorithms' arguments, and argparse types for the command lines' numeric flags.

Every check raises ``TypeError`` (wrong kind of value, e.g. the string ``"0.1"``) or ``ValueError`` (NaN, infinite or
out of range) with a message naming the parameter and its allowed values, before any network or buffer is built.
The number checks themselves live in :mod:`bimanual_gym.checks`, shared with the envs.
"""

from __future__ import annotations

import argparse
import inspect
from collections.abc import Callable, Mapping
from typing import Any

from gymnasium import spaces

from bimanual_gym.checks import check_count, check_real

__all__ = [
    "check_agent_count",
    "check_count",
    "check_maddpg_arguments",
    "check_network_widths",
    "check_off_policy_arguments",
    "check_policy_class",
    "check_real",
    "check_sac_arguments",
    "non_negative_int",
    "positive_float",
    "positive_int",
]


def _learning_rate(name: str, value: object) -> None:
    if not callable(value):  # a schedule is checked by SB3 when it is called
        check_real(name, value, low=0.0, low_open=True)


def _gradient_steps(name: str, value: object) -> None:
    if value != -1:  # SB3: -1 means as many gradient steps as env steps collected
        check_count(name, value, minimum=1)


#: SB3 off-policy arguments and their rules, checked when passed to SAC or MADDPG
_OFF_POLICY_RULES: dict[str, Callable[[str, object], Any]] = {
    "learning_rate": _learning_rate,
    "buffer_size": lambda name, value: check_count(name, value, minimum=1),
    "learning_starts": lambda name, value: check_count(name, value, minimum=0),
    "batch_size": lambda name, value: check_count(name, value, minimum=1),
    "tau": lambda name, value: check_real(name, value, low=0.0, high=1.0),
    "gamma": lambda name, value: check_real(name, value, low=0.0, high=1.0),
    "gradient_steps": _gradient_steps,
    "target_update_interval": lambda name, value: check_count(name, value, minimum=1),
}


def check_off_policy_arguments(arguments: Mapping[str, object]) -> None:
    """Check the SB3 off-policy arguments among ``arguments`` (``batch_size >= 1``, ``gamma`` in ``[0, 1]``, ...);
    arguments without a rule here are left to SB3."""
    for name, value in arguments.items():
        if name in _OFF_POLICY_RULES:
            _OFF_POLICY_RULES[name](name, value)


def _check_ent_coef(ent_coef: object) -> None:
    allowed = "'auto', 'auto_<initial value > 0>' or a fixed number > 0"
    if isinstance(ent_coef, str):
        if ent_coef == "auto":
            return
        prefix, _, initial = ent_coef.partition("_")
        try:
            value = float(initial)
        except ValueError:
            value = None
        if prefix != "auto" or value is None or not value > 0 or value == float("inf"):
            raise ValueError(f"ent_coef must be {allowed}, got {ent_coef!r}")
        return
    try:
        check_real("ent_coef", ent_coef, low=0.0, low_open=True)
    except (TypeError, ValueError) as error:
        raise type(error)(f"ent_coef must be {allowed}, got {ent_coef!r}") from None


def check_sac_arguments(dair_coef: object, ent_coef: object, target_entropy: object, **off_policy: object) -> None:
    """Arguments of :class:`sb3_dair.SAC`: ``dair_coef >= 0`` (0 is the Attention baseline), ``ent_coef`` ``"auto"``,
    ``"auto_<init>"`` or a fixed temperature > 0, ``target_entropy`` ``"auto"`` or a finite number, and the SB3
    off-policy arguments (see :func:`check_off_policy_arguments`)."""
    check_real("dair_coef", dair_coef, low=0.0)
    _check_ent_coef(ent_coef)
    if target_entropy != "auto":
        try:
            check_real("target_entropy", target_entropy)
        except (TypeError, ValueError) as error:
            raise type(error)(f"target_entropy must be 'auto' or a finite number, got {target_entropy!r}") from None
    check_off_policy_arguments(off_policy)


def check_maddpg_arguments(
    n_agents: object,
    exploration_noise_std: object,
    policy_delay: object,
    target_policy_noise: object,
    target_noise_clip: object,
    **off_policy: object,
) -> None:
    """Arguments of :class:`sb3_dair.MADDPG`: ``n_agents`` ``None`` or >= 1, the noise scales finite and >= 0 (0
    turns that noise off), ``policy_delay >= 1``, and the SB3 off-policy arguments."""
    if n_agents is not None:
        check_count("n_agents", n_agents, minimum=1)
    check_real("exploration_noise_std", exploration_noise_std, low=0.0)
    check_count("policy_delay", policy_delay, minimum=1)
    check_real("target_policy_noise", target_policy_noise, low=0.0)
    check_real("target_noise_clip", target_noise_clip, low=0.0)
    check_off_policy_arguments(off_policy)


def check_agent_count(n_agents: int | None, observation_space: spaces.Space | None) -> None:
    """An explicit ``n_agents`` must equal the number of robots of a bimanual_gym entity observation space."""
    if n_agents is None or not isinstance(observation_space, spaces.Dict) or "robots" not in observation_space.spaces:
        return
    n_robots = observation_space["robots"].shape[0]
    if n_agents != n_robots:
        raise ValueError(
            f"n_agents must equal the env's number of robots ({n_robots}, the rows of observation['robots']), got "
            f"{n_agents}; leave n_agents=None to read it from the env"
        )


def check_network_widths(**widths: object) -> None:
    """Widths of the DAIR networks (``embed_dim``, and ``attention_dim`` / ``head_dim`` when not ``None``): integers
    >= 1."""
    for name, value in widths.items():
        if value is not None:
            check_count(name, value, minimum=1)


def _saved_by(policy_class: type) -> str:
    """The algorithm that trains ``policy_class``, as users import it (from the module layout of SB3 and sb3_dair)."""
    module = policy_class.__module__
    parts = module.split(".")
    if parts[:2] == ["sb3_dair", "dair"]:
        return "sb3_dair.SAC"
    if parts[:2] == ["sb3_dair", "maddpg"]:
        return "sb3_dair.MADDPG"
    if parts[0] in ("stable_baselines3", "sb3_contrib") and len(parts) >= 2:
        return f"{parts[0]}.{parts[1].upper()}"
    return f"the algorithm of {module}.{policy_class.__qualname__}"


def check_policy_class(algorithm: str, policy: object, base: type) -> None:
    """A policy class must subclass ``base`` (policy names are resolved, and refused, by the algorithm itself).

    ``Algorithm.load`` passes the policy class stored in the zip here, so a zip saved by another algorithm (e.g.
    ``MADDPG.load`` of a DAIR model) is refused with the name of the algorithm that saved it.
    """
    if isinstance(policy, str) or (inspect.isclass(policy) and issubclass(policy, base)):
        return
    if not inspect.isclass(policy):
        raise TypeError(f"{algorithm} policy must be a policy name or a {base.__name__} class, got {policy!r}")
    saver = _saved_by(policy)
    raise TypeError(
        f"{algorithm} needs a {base.__name__}, got {policy.__name__}: a model saved with {saver}? Load such a zip with "
        f"{saver}.load"
    )


def _argparse_type(check: Callable[[str, object], Any], convert: Callable[[str], Any], what: str):
    def parse(text: str):
        try:
            return check("value", convert(text))
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None

    parse.__name__ = what  # argparse names the type in its "invalid <type> value" messages
    return parse


#: argparse ``type=`` for flags such as ``--threads``, ``--fps``, ``--episodes``: an integer >= 1
positive_int = _argparse_type(lambda name, value: check_count(name, value, minimum=1), int, "an integer >= 1")
#: argparse ``type=`` for counts that may be 0 (``--step``, ``--seed`` offsets)
non_negative_int = _argparse_type(lambda name, value: check_count(name, value, minimum=0), int, "an integer >= 0")
#: argparse ``type=`` for positive real flags (``--conflict-distance``)
positive_float = _argparse_type(
    lambda name, value: check_real(name, value, low=0.0, low_open=True), float, "a finite number > 0"
)
