"""The safe reader of the Python-like strings in zoo hyperparameter files (no ``eval``).

rl-baselines3-zoo writes some hyperparameters as strings of Python, e.g.
``policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"``.
:func:`parse_expression` reads exactly these forms and nothing else. The text is parsed with
``ast.parse(mode="eval")`` and the tree is walked; only the nodes below are accepted and no code
of the text is ever executed.

Grammar (every other construct is a :class:`~agents.errors.ConfigError` naming the key)::

    value    := number | string | True | False | None
              | "-" number | "+" number
              | "[" value, ... "]" | "(" value, ... ")"
              | "{" string: value, ... "}"
              | "dict(" name=value, ... ")"           keyword arguments only
              | "nn." ACTIVATION | "th.nn." ACTIVATION | "torch.nn." ACTIVATION
              | "th.optim." OPTIMIZER | "torch.optim." OPTIMIZER | "RMSpropTFLike"

``ACTIVATION`` is one of :data:`ACTIVATIONS` (``torch.nn`` activation classes), ``OPTIMIZER`` one of
:data:`OPTIMIZERS` (``torch.optim`` classes); ``RMSpropTFLike`` is Stable-Baselines3's TF-like
RMSprop. Numbers must be finite. Texts are limited to :data:`MAX_LENGTH` characters and
:data:`MAX_DEPTH` levels of nesting. The ``lin_<x>`` schedules are plain strings and are read by
:mod:`agents.hyperparams`.
"""

from __future__ import annotations

import ast
import math
from typing import Any

from .errors import ConfigError

__all__ = ["ACTIVATIONS", "MAX_DEPTH", "MAX_LENGTH", "OPTIMIZERS", "parse_expression"]

#: ``torch.nn`` activation classes a hyperparameter may name (``nn.ReLU``, ...).
ACTIVATIONS: frozenset[str] = frozenset(
    {
        "CELU",
        "ELU",
        "GELU",
        "Hardsigmoid",
        "Hardswish",
        "Hardtanh",
        "Identity",
        "LeakyReLU",
        "LogSigmoid",
        "Mish",
        "PReLU",
        "ReLU",
        "ReLU6",
        "RReLU",
        "SELU",
        "SiLU",
        "Sigmoid",
        "Softplus",
        "Softsign",
        "Tanh",
        "Tanhshrink",
    }
)
#: ``torch.optim`` optimizer classes a hyperparameter may name (``th.optim.Adam``, ...).
OPTIMIZERS: frozenset[str] = frozenset(
    {"Adadelta", "Adagrad", "Adam", "AdamW", "Adamax", "ASGD", "NAdam", "RAdam", "RMSprop", "SGD"}
)
#: Longest accepted text (characters).
MAX_LENGTH: int = 10_000
#: Deepest accepted nesting of lists, tuples, dicts and calls.
MAX_DEPTH: int = 20


def _dotted(node: ast.expr) -> str | None:
    """``a.b.c`` as a string if ``node`` is a chain of plain names, else ``None``."""
    parts: list[str] = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    parts.append(node.id)
    return ".".join(reversed(parts))


def _resolve_name(dotted: str, key: str) -> Any:
    head, _, last = dotted.rpartition(".")
    if head in ("nn", "th.nn", "torch.nn"):
        if last not in ACTIVATIONS:
            raise ConfigError(
                f"hyperparameter {key!r}: {dotted!r} is not an allowed activation "
                f"(allowed: {', '.join(sorted(ACTIVATIONS))})"
            )
        from torch import nn

        return getattr(nn, last)
    if head in ("th.optim", "torch.optim"):
        if last not in OPTIMIZERS:
            raise ConfigError(
                f"hyperparameter {key!r}: {dotted!r} is not an allowed optimizer "
                f"(allowed: {', '.join(sorted(OPTIMIZERS))})"
            )
        import torch.optim

        return getattr(torch.optim, last)
    if dotted == "RMSpropTFLike":
        from stable_baselines3.common.sb2_compat.rmsprop_tf_like import RMSpropTFLike

        return RMSpropTFLike
    raise ConfigError(
        f"hyperparameter {key!r}: the name {dotted!r} is not allowed "
        "(allowed: nn.<Activation>, th.optim.<Optimizer>, RMSpropTFLike, True, False, None)"
    )


def _number(value: Any, key: str) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"hyperparameter {key!r}: numbers must be finite, got {value!r}")
    return value


def _convert(node: ast.expr, key: str, depth: int) -> Any:
    if depth > MAX_DEPTH:
        raise ConfigError(f"hyperparameter {key!r}: nested deeper than {MAX_DEPTH} levels")
    if isinstance(node, ast.Constant):
        value = node.value
        if value is None or isinstance(value, (bool, str)):
            return value
        if isinstance(value, (int, float)):
            return _number(value, key)
        raise ConfigError(f"hyperparameter {key!r}: constant {value!r} is not allowed")
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        operand = node.operand
        if (
            isinstance(operand, ast.Constant)
            and isinstance(operand.value, (int, float))
            and not isinstance(operand.value, bool)
        ):
            value = operand.value
            return _number(-value if isinstance(node.op, ast.USub) else value, key)
        raise ConfigError(f"hyperparameter {key!r}: a sign is only allowed before a number")
    if isinstance(node, ast.List):
        return [_convert(item, key, depth + 1) for item in node.elts]
    if isinstance(node, ast.Tuple):
        return tuple(_convert(item, key, depth + 1) for item in node.elts)
    if isinstance(node, ast.Dict):
        out: dict[Any, Any] = {}
        for k, v in zip(node.keys, node.values, strict=True):
            if not (isinstance(k, ast.Constant) and isinstance(k.value, str)):
                raise ConfigError(
                    f"hyperparameter {key!r}: dictionary keys must be strings (no ** unpacking)"
                )
            out[k.value] = _convert(v, key, depth + 1)
        return out
    if isinstance(node, ast.Call):
        if not (isinstance(node.func, ast.Name) and node.func.id == "dict"):
            raise ConfigError(
                f"hyperparameter {key!r}: only dict(...) may be called, got "
                f"{ast.unparse(node.func)!r}(...)"
            )
        if node.args:
            raise ConfigError(f"hyperparameter {key!r}: dict(...) takes keyword arguments only")
        result: dict[str, Any] = {}
        for keyword in node.keywords:
            if keyword.arg is None:
                raise ConfigError(f"hyperparameter {key!r}: ** unpacking is not allowed")
            result[keyword.arg] = _convert(keyword.value, key, depth + 1)
        return result
    if isinstance(node, (ast.Name, ast.Attribute)):
        dotted = _dotted(node)
        if dotted is None:
            raise ConfigError(
                f"hyperparameter {key!r}: attribute access {ast.unparse(node)!r} is not allowed"
            )
        return _resolve_name(dotted, key)
    raise ConfigError(
        f"hyperparameter {key!r}: {type(node).__name__} expressions are not allowed "
        f"({ast.unparse(node)[:60]!r})"
    )


def parse_expression(text: str, key: str) -> Any:
    """Read a zoo hyperparameter string into its value, without executing anything.

    Args:
        text: The string from the hyperparameter file, e.g. ``"dict(net_arch=[64, 64])"``.
        key: The hyperparameter's name, used in error messages.

    Returns:
        The value: dicts, lists, tuples, numbers, strings, booleans, ``None``, and the allowed
        ``torch`` classes.

    Raises:
        ConfigError: Naming ``key``, for text outside the grammar of the module docstring.
    """
    if not isinstance(text, str):
        raise ConfigError(f"hyperparameter {key!r}: expected a string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ConfigError(f"hyperparameter {key!r}: longer than {MAX_LENGTH} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as error:
        detail = getattr(error, "msg", None) or type(error).__name__
        raise ConfigError(f"hyperparameter {key!r}: cannot parse {text!r} ({detail})") from None
    return _convert(tree.body, key, 0)
