"""The one parser of argument and config values: Python literals and an allow-list of names, never ``eval``.

Every ``key:value`` / ``key=value`` argument (``--env-kwargs``, ``-params`` / ``--hyperparams``) and every string value
of a config file that rl_zoo3 would ``eval`` (``policy_kwargs: "dict(net_arch=[64, 64])"``) goes through
:func:`parse_value`. Accepted:

- literals: numbers, strings, ``True`` / ``False`` / ``None``, tuples, lists, dicts, sets, ``-x``, ``inf``;
- ``dict(key=value, ...)``, ``list(...)``, ``tuple(...)`` of accepted values;
- the names of :data:`ALLOWED_NAMES` (activation functions ``nn.ReLU``, optimisers ``th.optim.Adam``, replay buffers
  ``HerReplayBuffer``, the sb3_dair classes, ...), bare or fully dotted (``torch.nn.ReLU``);
- a bare word that is no allowed name is the string itself (``reward_type=sparse``), and so is text that is not a
  Python expression at all; other strings are quoted (``path:'runs/a.zip'``).

Anything else (a call of another function, an attribute of another object, ``__import__(...)``, a lambda, an
operator) raises :class:`UnsafeValueError` naming the argument and what was refused, before anything runs.
"""

from __future__ import annotations

import ast
import importlib
from collections.abc import Iterable, Mapping
from functools import cache
from typing import Any

#: names a value may use -> the object's import path (``module:attribute``), imported only when used
ALLOWED_NAMES: dict[str, str] = {
    **{
        f"nn.{name}": f"torch.nn:{name}"
        for name in ("ReLU", "Tanh", "ELU", "LeakyReLU", "GELU", "SiLU", "Sigmoid", "Softplus", "Mish", "Identity")
    },
    **{f"optim.{name}": f"torch.optim:{name}" for name in ("Adam", "AdamW", "SGD", "RMSprop")},
    "HerReplayBuffer": "stable_baselines3:HerReplayBuffer",
    "ReplayBuffer": "stable_baselines3.common.buffers:ReplayBuffer",
    "DictReplayBuffer": "stable_baselines3.common.buffers:DictReplayBuffer",
    "RolloutBuffer": "stable_baselines3.common.buffers:RolloutBuffer",
    "DictRolloutBuffer": "stable_baselines3.common.buffers:DictRolloutBuffer",
    "FlattenExtractor": "stable_baselines3.common.torch_layers:FlattenExtractor",
    "CombinedExtractor": "stable_baselines3.common.torch_layers:CombinedExtractor",
    "NatureCNN": "stable_baselines3.common.torch_layers:NatureCNN",
    "NormalActionNoise": "stable_baselines3.common.noise:NormalActionNoise",
    "OrnsteinUhlenbeckActionNoise": "stable_baselines3.common.noise:OrnsteinUhlenbeckActionNoise",
    "DairPolicy": "sb3_dair.dair.policies:DairPolicy",
    "EntityAttentionNet": "sb3_dair:EntityAttentionNet",
    "ScaledCombinedExtractor": "sb3_dair.mlp.extractors:ScaledCombinedExtractor",
    "PerAgentMlpPolicy": "sb3_dair.mlp.policies:PerAgentMlpPolicy",
    "BimanualMetricsCallback": "sb3_dair.callbacks:BimanualMetricsCallback",
    "BimanualEvalCallback": "sb3_dair.callbacks:BimanualEvalCallback",
}
#: prefixes under which the names above are also written (``th.nn.ReLU``, ``torch.optim.Adam``, ``sb3_dair.X``)
_PREFIXES = {"nn.": ("th.nn.", "torch.nn."), "optim.": ("th.optim.", "torch.optim.")}
#: constants that are not Python literals
_CONSTANTS = {"inf": float("inf"), "nan": float("nan")}
#: callables that build containers from accepted values
_CONTAINERS = {"dict": dict, "list": list, "tuple": tuple}


class UnsafeValueError(ValueError):
    """A value that would need code to run; raised before anything runs."""


@cache
def _aliases() -> dict[str, str]:
    aliases = dict(ALLOWED_NAMES)
    for name, target in ALLOWED_NAMES.items():
        for short, longer in _PREFIXES.items():
            if name.startswith(short):
                aliases.update({prefix + name.removeprefix(short): target for prefix in longer})
        module, attribute = target.split(":")
        aliases[f"{module}.{attribute}"] = target
    return aliases


def import_target(target: str) -> Any:
    """The object of a ``module:attribute`` path (the values of :data:`ALLOWED_NAMES`)."""
    module, attribute = target.split(":")
    return getattr(importlib.import_module(module), attribute)


def _dotted(node: ast.AST) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute) and (base := _dotted(node.value)) is not None:
        return f"{base}.{node.attr}"
    return None


class _Converter:
    def __init__(self, names: Mapping[str, Any], where: str, text: str):
        self.names, self.where, self.text = names, where, text

    def refuse(self, node: ast.AST, why: str) -> UnsafeValueError:
        snippet = ast.get_source_segment(self.text, node) or type(node).__name__
        return UnsafeValueError(
            f"{self.where}: {why}: {snippet!r} in {self.text!r}. Values are Python literals, dict(...)/list(...)/"
            f"tuple(...) of them, or an allowed name (sb3_dair.tools.args.ALLOWED_NAMES); quote other strings "
            "('text'); nothing is evaluated as code"
        )

    def name(self, node: ast.AST) -> Any:
        dotted = _dotted(node)
        if dotted in self.names:
            return self.names[dotted]
        if dotted in _CONSTANTS:
            return _CONSTANTS[dotted]
        if dotted in _aliases():
            return import_target(_aliases()[dotted])
        raise self.refuse(node, "name not allowed")

    def __call__(self, node: ast.AST) -> Any:
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            items = [self(item) for item in node.elts]
            return {ast.Tuple: tuple, ast.List: list, ast.Set: set}[type(node)](items)
        if isinstance(node, ast.Dict):
            if any(key is None for key in node.keys):
                raise self.refuse(node, "'**' unpacking not allowed")
            return {self(key): self(value) for key, value in zip(node.keys, node.values, strict=True)}
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            operand = self(node.operand)
            if isinstance(operand, bool) or not isinstance(operand, (int, float, complex)):
                raise self.refuse(node, "sign of a non-number")
            return -operand if isinstance(node.op, ast.USub) else operand
        if isinstance(node, (ast.Name, ast.Attribute)):
            return self.name(node)
        if isinstance(node, ast.Call):
            function = _dotted(node.func) or ""
            container = _CONTAINERS.get(function) or (
                self.names.get(function) if callable(self.names.get(function)) else None
            )
            if container is None:
                raise self.refuse(node, "call not allowed (only dict(...), list(...), tuple(...))")
            if any(keyword.arg is None for keyword in node.keywords) or any(
                isinstance(arg, ast.Starred) for arg in node.args
            ):
                raise self.refuse(node, "'*' / '**' unpacking not allowed")
            args = [self(arg) for arg in node.args]
            return container(*args, **{keyword.arg: self(keyword.value) for keyword in node.keywords})
        raise self.refuse(node, f"{type(node).__name__} expression not allowed")


def parse_value(text: str, where: str = "value", names: Mapping[str, Any] | None = None) -> Any:
    """The value a ``key:value`` argument or a config string stands for (see the module docstring).

    :param text: the text after ``:`` / ``=``, or a config string
    :param where: what the value is, for the error message (e.g. ``"--env-kwargs n_objects"``)
    :param names: more names allowed in this context (name -> object; callables may be called with accepted
        values), e.g. ``Box`` when reading the description of a saved space
    :raises UnsafeValueError: the text is an expression that is no literal and no allowed name
    """
    if not isinstance(text, str):
        raise TypeError(f"{where}: expected a string, got {type(text).__name__}")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        return text  # not a Python expression: the string itself
    body = tree.body
    names = names or {}
    if isinstance(body, ast.Name) and body.id not in names and body.id not in _CONSTANTS and body.id not in _aliases():
        return text.strip()  # a bare word: a string (reward_type=sparse)
    return _Converter(names, where, text.strip())(body)


def parse_pairs(pairs: Iterable[str], separator: str, option: str) -> dict[str, Any]:
    """``["key<separator>value", ...]`` -> ``{key: parse_value(value)}``.

    :param pairs: the arguments, e.g. ``["n_objects:2", "policy_kwargs:dict(embed_dim=8)"]``
    :param separator: ``":"`` (rl_zoo3's syntax) or ``"="``
    :param option: the option name, for error messages (``"--env-kwargs"``)
    :raises ValueError: a pair without separator or with a key that is no identifier; an unsafe value
    """
    parsed: dict[str, Any] = {}
    for pair in pairs:
        key, found, text = pair.partition(separator)
        if not found or not key.isidentifier():
            raise ValueError(f"{option} takes key{separator}value pairs (key an identifier), got {pair!r}")
        parsed[key] = parse_value(text, where=f"{option} {key}")
    return parsed


def parse_config_strings(entry: Mapping[str, Any], keys: Iterable[str], where: str) -> dict[str, Any]:
    """A copy of a config entry whose string values of ``keys`` are replaced by :func:`parse_value` of them.

    Used for the values rl_zoo3 would ``eval`` (``policy_kwargs``, ``replay_buffer_class``, ``normalize``, ...).
    """
    parsed = dict(entry)
    for key in keys:
        if isinstance(parsed.get(key), str):
            parsed[key] = parse_value(parsed[key], where=f"{where}.{key}")
    return parsed
