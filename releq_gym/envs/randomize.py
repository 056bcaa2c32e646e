"""Domain randomisation inside the kernel: physical parameters drawn per episode and per
sub-environment (the environments' ``randomize`` keyword).

``randomize = {keyword: w}`` (relative half-widths, dimensionless, ``0 <= w < 1``) names physical
keywords of the environment (``mass``, ``inertia``, ``arm`` of the planar body; ``inertia`` of the
satellite; ``inertia``, ``masses`` of the underwater vehicle). At every reset of a (sub-)
environment, before the initial state is drawn, its generator draws ``u ~ U(-1, 1)`` per component,
keyword by keyword in the order of the mapping, and the episode simulates
``p = p_nominal (1 + w u)``:

* the system ``builder(**{**nominal, **drawn})`` goes through the constructor's checks (the
  assumptions, the conditioning, the integrator's resolution; an invalid draw raises a
  ``ValueError`` naming ``randomize`` and the drawn values), then its ``I``, ``I^{-1}``, body forces
  and speed row become the sub-environment's *model row* (:mod:`releq_gym.envs.layout`), which
  the compiled step reads in place of the shared system;
* ``info["parameters"]`` holds the drawn values (batched: one array per keyword), and
  ``env.unwrapped.system`` stays the nominal system (the model the scripted and MPC agents know).

Every width 0 (or no ``randomize``) draws nothing and leaves the episode bit for bit as without
the keyword. The single environment is the batch of one, so a sub-environment of the vector
environment reproduces the single environment with the same seed bit for bit, parameters
included. Each draw costs one system construction in Python (about 1 ms for the planar body and
the satellite, 4 ms for the underwater vehicle on a 2.1 GHz Xeon), paid at each reset.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..mechanics import MechanicalSystem
from ..validation import ArgumentTypeError, nonnegative
from .config import TaskConfig

__all__ = ["ParameterRandomizer", "batched_parameters", "draw_parameters", "parameter_widths"]


def parameter_widths(
    widths: Any, physical: Mapping[str, Any], owner: str, where: str = "randomize"
) -> dict[str, float]:
    """Validated relative half-widths ``{keyword: w}`` (``0 <= w < 1``) of physical keywords.

    Raises:
        TypeError: If ``widths`` is not a mapping (or ``None``).
        ValueError: For a keyword that is not one of ``physical`` (the message lists them and
            names ``owner``), or a width that is negative, not finite or ``>= 1``.
    """
    if widths is None:
        return {}
    if not isinstance(widths, Mapping):
        raise ArgumentTypeError(
            f"{where} must be a mapping {{parameter: relative half-width}} or None, got {widths!r}"
        )
    out: dict[str, float] = {}
    for name, width in widths.items():
        if name not in physical:
            known = ", ".join(sorted(physical)) or "none"
            raise ValueError(
                f"{where}: {name!r} is not a physical parameter of {owner}; known: {known}"
            )
        w = nonnegative(f"{where}[{name!r}]", width)
        if w >= 1.0:
            raise ValueError(
                f"{where}[{name!r}] must be < 1 (a relative half-width), got {width!r}"
            )
        out[str(name)] = w
    return out


def draw_parameters(
    rng: np.random.Generator, nominal: Mapping[str, Any], widths: Mapping[str, float]
) -> dict[str, Any]:
    """``{keyword: nominal (1 + w u)}`` for every keyword of ``widths``, ``u ~ U(-1, 1)`` drawn
    from ``rng`` keyword by keyword (one ``u`` per component of a tuple)."""
    out: dict[str, Any] = {}
    for name, w in widths.items():
        value = nominal[name]
        if isinstance(value, (int, float)):
            out[name] = float(value) * (1.0 + w * float(rng.uniform(-1.0, 1.0)))
        else:
            u = rng.uniform(-1.0, 1.0, size=len(value))
            out[name] = tuple(float(v) * (1.0 + w * float(x)) for v, x in zip(value, u))
    return out


class ParameterRandomizer:
    """The ``randomize`` keyword of an environment: draws and model rows (see the module).

    Args:
        config: The nominal task settings (the drawn systems keep every other setting).
        physical: The nominal physical keywords of the environment.
        builder: Makes the system from the physical keywords (``None``: the environment has none).
        widths: The ``randomize`` keyword.
        owner: The environment's name, for error messages.

    Raises:
        TypeError, ValueError: As :func:`parameter_widths`; ``ValueError`` if widths are given to
            an environment without physical parameters.
    """

    def __init__(
        self,
        config: TaskConfig,
        physical: Mapping[str, Any],
        builder: Callable[..., MechanicalSystem] | None,
        widths: Any,
        owner: str,
    ) -> None:
        self.config = config
        self.physical = dict(physical)
        self.builder = builder
        self.widths = parameter_widths(widths, self.physical, owner)
        if self.active and builder is None:  # pragma: no cover - physical implies a builder
            raise ValueError(f"randomize: {owner} has no physical parameters to draw")
        lay = config.layout
        self.width = lay.model_width

    @property
    def active(self) -> bool:
        """Whether some width is positive (otherwise nothing is drawn)."""
        return any(w > 0.0 for w in self.widths.values())

    def empty(self, rows: int) -> np.ndarray:
        """The model array of ``rows`` sub-environments (``0`` rows when inactive)."""
        return np.zeros((rows if self.active else 0, self.width))

    def draw(self, rng: np.random.Generator) -> dict[str, Any]:
        """One episode's drawn keywords (:func:`draw_parameters`)."""
        return draw_parameters(rng, self.physical, self.widths)

    def model_row(self, drawn: Mapping[str, Any]) -> np.ndarray:
        """The model row of the system with the ``drawn`` keywords (validated as a constructor's).

        Raises:
            ValueError: If the drawn system fails a check (naming ``randomize`` and the values).
        """
        assert self.builder is not None
        c0 = self.config
        try:
            system = self.builder(**{**self.physical, **drawn})
            c = dataclasses.replace(c0, system=system)
        except ValueError as error:
            raise ValueError(
                f"randomize: the drawn parameters {dict(drawn)} give an invalid system ({error}); "
                "choose smaller widths"
            ) from None
        lay = c0.layout
        n, m = lay.n, lay.m
        xi_re = slice(lay.p_xi_re, lay.p_xi_re + n)
        if c.code != c0.code or not np.array_equal(c.params[xi_re], c0.params[xi_re]):
            raise ValueError(
                f"randomize: the drawn parameters {dict(drawn)} move xi_re in the task's body "
                "frame; the pose error is defined for the nominal one"
            )
        row = np.empty(lay.model_width)
        row[lay.m_I : lay.m_I + n * n] = c.I.ravel()
        row[lay.m_Iinv : lay.m_Iinv + n * n] = c.Iinv.ravel()
        row[lay.m_forces : lay.m_forces + n * m] = c.params[lay.p_forces : lay.p_forces + n * m]
        row[lay.m_speed_row : lay.m_speed_row + n] = c.params[lay.p_speed_row : lay.p_speed_row + n]
        row[lay.m_diagonal] = c.params[lay.p_diagonal]
        return row


def batched_parameters(drawn: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """``info["parameters"]`` of a vector environment: one array per keyword (leading axis the
    sub-environments)."""
    if not drawn:
        return {}
    return {name: np.array([d[name] for d in drawn], dtype=float) for name in drawn[0]}
