"""Bad input to the math core: Lie groups, example systems, ``MechanicalSystem``, the assumption
checker, input recombination and the control library. Every case asserts the error (or warning)
type and that the message names the offending input."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from releq_gym.control import (
    change_speed_steps,
    configuration_inversion,
    speed_control,
    speed_inversion,
)
from releq_gym.control.regime import RegimeWarning
from releq_gym.lie import GROUPS, SE2, SE3, SO3
from releq_gym.mechanics import MechanicalSystem, recombine_inputs, rkmk4_step
from releq_gym.systems import planar_body, satellite, underwater_vehicle
from releq_gym.validation import ArgumentTypeError

E = np.eye(3)
REFLECTION = np.diag([-1.0, 1.0, 1.0])


def _planar():
    return planar_body()


def _on_re(system, sigma=0.3):
    return system.group.identity(), sigma * system.xi_re


# ----------------------------------------------------------------------------- Lie groups
LIE_CASES = [
    ("SO3.exp wrong length", lambda: SO3.exp([1.0, 2.0]), ValueError, "xi must be a vector of 3"),
    ("SE3.exp wrong length", lambda: SE3.exp(np.zeros(3)), ValueError, "xi must be a vector of 6"),
    (
        "SE2.log wrong matrix",
        lambda: SE2.log(np.eye(4)),
        ValueError,
        r"g must be a \(3, 3\) matrix",
    ),
    ("SE3.Ad wrong matrix", lambda: SE3.Ad(np.eye(3)), ValueError, r"g must be a \(4, 4\) matrix"),
    (
        "SO3.vee wrong matrix",
        lambda: SO3.vee(np.eye(2)),
        ValueError,
        r"X must be a \(3, 3\) matrix",
    ),
    ("project wrong shape", lambda: SO3.project(np.eye(4)), ValueError, r"g must be a \(3, 3\)"),
    (
        "2 I off SO(3)",
        lambda: SO3.check_element("g", 2 * E),
        ValueError,
        "g is not an element of SO",
    ),
    (
        "reflection off SO(3)",
        lambda: SO3.check_element("g", REFLECTION),
        ValueError,
        "g is not an element",
    ),
    (
        "SE(2) last row",
        lambda: SE2.check_element("g", np.array([[1, 0, 0], [0, 1, 0], [1, 0, 1.0]])),
        ValueError,
        "g is not an element of SE",
    ),
    (
        "NaN group element",
        lambda: SE3.check_element("h", np.full((4, 4), np.nan)),
        ValueError,
        "h must be finite",
    ),
]

# ----------------------------------------------------------------------------- systems
SYSTEM_CASES = [
    ("planar mass 0", lambda: planar_body(mass=0.0), ValueError, "mass must be positive"),
    (
        "planar inertia inf",
        lambda: planar_body(inertia=math.inf),
        ValueError,
        "inertia must be finite",
    ),
    ("planar arm string", lambda: planar_body(arm="long"), ArgumentTypeError, "arm"),
    (
        "planar mass bool",
        lambda: planar_body(mass=True),
        TypeError,
        "mass must be finite and a number",
    ),
    (
        "satellite two values",
        lambda: satellite((1.0, 2.0)),
        ValueError,
        "inertia must be a sequence",
    ),
    ("satellite J1 = J2", lambda: satellite((2.0, 2.0, 1.0)), ValueError, "Assumption 2"),
    (
        "underwater mass -1",
        lambda: underwater_vehicle(masses=(1, -1, 2)),
        ValueError,
        r"masses\[1\]",
    ),
    (
        "underwater inertia NaN",
        lambda: underwater_vehicle(inertia=(1, 2, math.nan)),
        ValueError,
        r"inertia\[2\]",
    ),
]

# ----------------------------------------------------------------------------- MechanicalSystem
MECHANICAL_CASES = [
    (
        "group not a class",
        lambda: MechanicalSystem("SO3", np.eye(3), E[:, :2], E[2]),  # type: ignore[arg-type]
        TypeError,
        "group must be a group class",
    ),
    (
        "inertia wrong shape",
        lambda: MechanicalSystem(SE3, np.eye(3), E[:, :2], E[2]),
        ValueError,
        r"inertia must be \(6, 6\)",
    ),
    (
        "inertia not symmetric",
        lambda: MechanicalSystem(
            SO3, np.array([[1, 0.5, 0], [0, 2, 0], [0, 0, 3.0]]), E[:, :2], E[2]
        ),
        ValueError,
        "inertia must be symmetric",
    ),
    (
        "inertia indefinite",
        lambda: MechanicalSystem(SO3, np.diag([1.0, -1.0, 2.0]), E[:, :2], E[2]),
        ValueError,
        "inertia must be positive definite",
    ),
    (
        "forces NaN",
        lambda: MechanicalSystem(SO3, np.eye(3), np.full((3, 2), np.nan), E[2]),
        ValueError,
        "forces must be finite",
    ),
    (
        "forces zero",
        lambda: MechanicalSystem(SO3, np.diag([1.0, 2, 3]), np.zeros((3, 2)), E[2]),
        ValueError,
        "forces must not all be zero",
    ),
    (
        "forces wrong rows",
        lambda: MechanicalSystem(SO3, np.eye(3), np.ones((2, 2)), E[2]),
        ValueError,
        r"forces must be \(3, m\)",
    ),
    (
        "xi_re zero",
        lambda: MechanicalSystem(SO3, np.diag([1.0, 2, 3]), E[:, :2], np.zeros(3)),
        ValueError,
        "xi_re must be nonzero",
    ),
    (
        "xi_re not a relative equilibrium",
        lambda: MechanicalSystem(SO3, np.diag([1.0, 2, 3]), E[:, :2], np.array([1.0, 1.0, 0.0])),
        ValueError,
        "xi_re = .* is not a relative equilibrium",
    ),
    (
        "xi_re strings",
        lambda: MechanicalSystem(SO3, np.eye(3), E[:, :2], ["a", "b", "c"]),
        ValueError,
        "xi_re must be an array of numbers",
    ),
    (
        "tol out of range",
        lambda: MechanicalSystem(SO3, np.diag([1.0, 2, 3]), E[:, :2], E[2], tol=2.0),
        ValueError,
        r"tol must be a number in \(0, 1\)",
    ),
    (
        "in_body_frame off the group",
        lambda: satellite().in_body_frame(2 * E),
        ValueError,
        "h is not an element of SO",
    ),
    ("b index 0", lambda: satellite().b(0), IndexError, "b_i exists for i in 1..2"),
    (
        "rkmk4 substeps 0",
        lambda: rkmk4_step(satellite(), E, E[2], None, 0.1, substeps=0),
        ValueError,
        "substeps must be >= 1",
    ),
]

# ----------------------------------------------------------------------------- assumptions
ASSUMPTION_CASES = [
    (
        "require standing on a fully actuated body",
        lambda: MechanicalSystem(SO3, np.diag([1.0, 2, 3]), np.eye(3), E[2]).require("standing"),
        ValueError,
        "standing fails .*xi_re is at relative distance",
    ),
    (
        "require assumption 5",
        lambda: MechanicalSystem(SO3, np.diag([1.0, 2, 3]), E[:, :1], E[2]).require("assumption_5"),
        ValueError,
        r"assumption 5 fails .*\|m - \(n - 1\)\| = 1",
    ),
    (
        "rotated thrusters fail assumption 2",
        lambda: MechanicalSystem(
            SO3, np.diag([1.0, 2, 3]), np.array([[1, -1], [1, 1], [0, 0.0]]) / np.sqrt(2), E[2]
        ).require("assumption_2"),
        ValueError,
        r"assumption 2 fails .*<b_\d : b_\d> lies off span\{b_i\} by .* of its scale",
    ),
    (
        "unknown assumption",
        lambda: satellite().assumptions()["assumption_9"],
        KeyError,
        "assumption_9",
    ),
    (
        "recombination of a single thruster",
        lambda: recombine_inputs(MechanicalSystem(SO3, np.diag([1.0, 2, 3]), E[:, :1], E[2])),
        ValueError,
        "recombine_inputs handles m = n - 1",
    ),
]

# ----------------------------------------------------------------------------- control library
CONTROL_CASES = [
    (
        "epsilon 0",
        lambda: speed_control(_planar(), 0.0, 1.0, 1, 0.3, *_on_re(_planar())),
        ValueError,
        "epsilon must lie in",
    ),
    (
        "epsilon 1.5",
        lambda: speed_control(_planar(), 1.5, 1.0, 1, 0.3, *_on_re(_planar())),
        ValueError,
        "epsilon must lie in",
    ),
    (
        "epsilon NaN",
        lambda: speed_control(_planar(), math.nan, 1.0, 1, 0.3, *_on_re(_planar())),
        ValueError,
        "epsilon must be finite",
    ),
    (
        "epsilon None",
        lambda: speed_control(_planar(), None, 1.0, 1, 0.3, *_on_re(_planar())),
        TypeError,
        "epsilon must be finite and a number",
    ),
    (
        "n_primitives 0",
        lambda: speed_control(_planar(), 0.1, 1.0, 0, 0.3, *_on_re(_planar())),
        ValueError,
        "n_primitives must be >= 1",
    ),
    (
        "n_primitives -3",
        lambda: speed_control(_planar(), 0.1, 1.0, -3, 0.3, *_on_re(_planar())),
        ValueError,
        "n_primitives must be >= 1",
    ),
    (
        "n_primitives 2.5",
        lambda: speed_control(_planar(), 0.1, 1.0, 2.5, 0.3, *_on_re(_planar())),
        TypeError,
        "n_primitives must be an integer",
    ),
    (
        "sigma inf",
        lambda: speed_control(_planar(), 0.1, 1.0, 1, math.inf, *_on_re(_planar())),
        ValueError,
        "sigma must be finite",
    ),
    (
        "rho NaN",
        lambda: speed_control(_planar(), 0.1, math.nan, 1, 0.3, *_on_re(_planar())),
        ValueError,
        "rho must be finite",
    ),
    (
        "rho wrong length",
        lambda: speed_control(_planar(), 0.1, [1.0, 2.0], 3, 0.3, *_on_re(_planar())),
        ValueError,
        r"rho must be a finite array of shape \(3,\)",
    ),
    (
        "xi NaN",
        lambda: speed_control(_planar(), 0.1, 1.0, 1, 0.3, np.eye(3), [0.0, np.nan, 0.3]),
        ValueError,
        "xi must be a finite array",
    ),
    (
        "xi wrong length",
        lambda: speed_control(_planar(), 0.1, 1.0, 1, 0.3, np.eye(3), [0.0, 0.3]),
        ValueError,
        r"xi must be a finite array of shape \(3,\)",
    ),
    (
        "g = 2 I",
        lambda: speed_control(_planar(), 0.1, 1.0, 1, 0.3, 2 * E, 0.3 * E[2]),
        ValueError,
        "g is not an element of SE",
    ),
    (
        "g a reflection",
        lambda: speed_control(satellite(), 0.1, 1.0, 1, 0.3, REFLECTION, 0.3 * E[2]),
        ValueError,
        "g is not an element of SO",
    ),
    (
        "g inf",
        lambda: speed_control(satellite(), 0.1, 1.0, 1, 0.3, np.full((3, 3), np.inf), 0.3 * E[2]),
        ValueError,
        "g must be finite",
    ),
    (
        "g0 off the group",
        lambda: speed_control(satellite(), 0.1, 1.0, 1, 0.3, E, 0.3 * E[2], g0=REFLECTION),
        ValueError,
        "g0 is not an element",
    ),
    (
        "rtol 0",
        lambda: speed_control(satellite(), 0.1, 1.0, 1, 0.3, E, 0.3 * E[2], rtol=0.0),
        ValueError,
        "rtol must lie in",
    ),
    (
        "samples_per_period -1",
        lambda: speed_control(satellite(), 0.1, 1.0, 1, 0.3, E, 0.3 * E[2], samples_per_period=-1),
        ValueError,
        "samples_per_period must be >= 0",
    ),
    (
        "change_speed g off the group",
        lambda: next(change_speed_steps(satellite(), 0.1, 0.3, 1.0, E, 2 * E, 0.3 * E[2])),
        ValueError,
        "g is not an element",
    ),
    (
        "change_speed eps 1.0",
        lambda: next(change_speed_steps(satellite(), 1.0, 0.3, 1.0, E, E, 0.3 * E[2])),
        ValueError,
        "eps must lie in",
    ),
    (
        "speed_inversion eta NaN",
        lambda: speed_inversion(satellite(), 0.3, [np.nan, 0, 0]),
        ValueError,
        "eta must be a finite array",
    ),
    (
        "configuration_inversion mu wrong length",
        lambda: configuration_inversion(satellite(), 0.3, [1.0]),
        ValueError,
        r"mu must be a finite array of shape \(2,\)",
    ),
    (
        "control on a system failing assumption 2",
        lambda: speed_control(
            MechanicalSystem(SO3, np.diag([1.0, 1.0, 3.0]), E[:, :2], E[2]),
            0.1,
            1.0,
            1,
            0.3,
            E,
            0.3 * E[2],
        ),
        ValueError,
        "assumption 2 fails",
    ),
]

ALL_CASES = LIE_CASES + SYSTEM_CASES + MECHANICAL_CASES + ASSUMPTION_CASES + CONTROL_CASES


@pytest.mark.parametrize(
    "call, error, match", [case[1:] for case in ALL_CASES], ids=[case[0] for case in ALL_CASES]
)
def test_bad_input_is_named(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_argument_type_errors_are_also_value_errors():
    with pytest.raises(ValueError, match="arm"):
        planar_body(arm="long")


# ----------------------------------------------------------------------------- regime warnings
def test_epsilon_outside_the_regime_warns_with_the_regime():
    system = satellite()
    with pytest.warns(RegimeWarning, match=r"eps = 0.999 is outside the regime 0 < eps <= 0.3"):
        speed_control(system, 0.999, 1.0, 1, 0.3, *_on_re(system), samples_per_period=0)


def test_xi_far_from_the_relative_equilibrium_warns_naming_xi():
    system = satellite()
    xi = np.array([0.5, -0.4, 0.3])  # |xi - sigma xi_re| ~ 0.6 >> eps = 0.1
    with pytest.warns(RegimeWarning, match=r"xi is far from sigma \* xi_re: .* > eps = 0.1"):
        speed_control(system, 0.1, 1.0, 1, 0.3, np.eye(3), xi, samples_per_period=0)


def test_g_far_from_g0_warns_naming_g():
    system = satellite()
    with pytest.warns(RegimeWarning, match=r"g is far from g0"):
        speed_control(
            system,
            0.1,
            1.0,
            1,
            0.3,
            SO3.exp([0.5, 0.0, 0.0]),
            0.3 * E[2],
            g0=E,
            samples_per_period=0,
        )


def test_inside_the_regime_nothing_warns():
    system = satellite()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RegimeWarning)
        speed_control(system, 0.1, 1.0, 1, 0.3, *_on_re(system), samples_per_period=0)


def test_every_group_rejects_off_group_matrices():
    for G in GROUPS.values():
        with pytest.raises(
            ValueError, match=f"g is not an element of {G.name.replace('(', '.').replace(')', '.')}"
        ):
            G.check_element("g", 2.0 * np.eye(G.matrix_dim))


def test_battery_size():
    assert len(ALL_CASES) >= 20
