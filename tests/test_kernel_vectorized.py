"""The block integrators compile to packed SIMD arithmetic (a regression to scalar code fails).

numba's on-disk cache hides the machine code of cached functions, so each integrator is compiled
afresh here from its Python source (same flags) and its assembly inspected: the hot loops must
hold packed double-precision multiplies and fused multiply-adds (``vmulpd``, ``vfmadd...pd``), at
least as many as scalar ones, and the integrators' explicit ``fma`` calls packed FMAs.
"""

from __future__ import annotations

import re
from pathlib import Path

import numba as nb
import numpy as np
import pytest

from releq_gym._numba import vector_width
from releq_gym.envs import task_kernels
from releq_gym.mechanics import kernels
from releq_gym.systems import planar_body, satellite, underwater_vehicle


def _cpu_flags() -> set[str]:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    match = re.search(r"^flags\s*:(.*)$", text, re.M)
    return set(match.group(1).split()) if match else set()


pytestmark = pytest.mark.skipif(
    not {"avx2", "fma"} <= _cpu_flags(), reason="needs an x86-64 processor with AVX2 and FMA"
)

CASES = {
    "SO(3)": (kernels._integrate_so3, satellite(), kernels.ROWS_3),
    "SE(2)": (kernels._integrate_se2, planar_body(), kernels.ROWS_3),
    "SE(3)": (kernels.integrate_block_se3, underwater_vehicle(), kernels.ROWS_SE3),
    # per-lane systems (randomize): I and I^-1 read from the block's rows
    "SO(3) lanes": (kernels._integrate_so3_lanes, satellite(), kernels.ROWS_3),
    "SE(2) lanes": (kernels._integrate_se2_lanes, planar_body(), kernels.ROWS_3),
    "SE(3) lanes": (kernels._integrate_se3_lanes_diagonal, underwater_vehicle(), kernels.ROWS_SE3),
}


@pytest.mark.parametrize("group", CASES)
def test_block_integrator_is_vectorized(group):
    function, system, rows = CASES[group]
    fresh = nb.njit(fastmath=kernels.FAST, error_model="numpy")(function.py_func)
    W = np.zeros(rows["LANES_WIDTH"] * kernels.BLOCK)
    fresh(system.inertia, system.inertia_inv, W, kernels.BLOCK, 0.05, 2)
    asm = "\n".join(fresh.inspect_asm().values())
    packed = len(re.findall(r"\bv(?:fn?m(?:add|sub)\d{3}pd|mulpd)\b", asm))
    scalar = len(re.findall(r"\bv(?:fn?m(?:add|sub)\d{3}sd|mulsd)\b", asm))
    assert packed >= 100, (packed, scalar)
    assert packed >= 0.5 * scalar, (packed, scalar)
    # the explicit fma calls (releq_gym._fma) reach the vector loop as packed fused multiply-adds
    fused = len(re.findall(r"\bvfn?m(?:add|sub)\d{3}pd\b", asm))
    assert fused >= 60, fused
    if vector_width().startswith("512"):  # releq_gym._numba: eight lanes per instruction
        assert len(re.findall(r"\bv(?:fn?m(?:add|sub)\d{3}pd|mulpd)\s+[^\n]*zmm", asm)) >= 50


def _lazy_evaluation(code, P, W, nb_, lanes):
    """The SE(2)/SO(3) evaluation of a step that leaves the output columns to ``info`` (the
    default): the group's literal ``outputs=False`` bodies alone, inlined here so that the
    assembly holds nothing else."""
    task_kernels._evaluate_group(code, False, P, W, nb_, lanes)


def _task_cases():
    import gymnasium as gym

    from releq_gym.envs import task_kernels_se3

    cases = {}
    for env_id in ("ReleqPlanarBody-v0", "ReleqSatellite-v0"):
        config = gym.make(env_id).unwrapped._config
        W = np.zeros(task_kernels._WIDTH * kernels.BLOCK)
        for lanes in (False, True):
            args = (config.code, config.params, W, kernels.BLOCK, lanes)
            cases[env_id, lanes, True] = (task_kernels._evaluate_lanes.py_func, args)
            cases[env_id, lanes, False] = (_lazy_evaluation, args)
    config = gym.make("ReleqUnderwaterVehicle-v0").unwrapped._config
    W = np.zeros(task_kernels_se3._WIDTH * kernels.BLOCK)
    for lanes, outputs, function in (
        (False, True, task_kernels_se3._costs),
        (True, True, task_kernels_se3._costs_lanes),
        (False, False, task_kernels_se3._costs_lazy),
        (True, False, task_kernels_se3._costs_lanes_lazy),
    ):
        cases["ReleqUnderwaterVehicle-v0", lanes, outputs] = (
            function.py_func,
            (config.params, W, kernels.BLOCK),
        )
    return cases


@pytest.mark.parametrize("outputs", [True, False], ids=["full", "lazy"])
@pytest.mark.parametrize("lanes", [False, True])
@pytest.mark.parametrize(
    "env_id", ["ReleqPlanarBody-v0", "ReleqSatellite-v0", "ReleqUnderwaterVehicle-v0"]
)
def test_task_evaluation_is_vectorized(env_id, lanes, outputs):
    """The lane-wise evaluation of the task (observation, costs, flags) is packed SIMD too, with
    the shared system and with per-lane systems, for a step that stores the output columns and
    for one that leaves them to ``info``."""
    function, args = _task_cases()[env_id, lanes, outputs]
    fresh = nb.njit(fastmath=kernels.FAST, error_model="numpy")(function)
    fresh(*args)
    asm = "\n".join(fresh.inspect_asm().values())
    packed = len(re.findall(r"\bv(?:fn?m(?:add|sub)\d{3}pd|mulpd|addpd|subpd)\b", asm))
    assert packed >= 60, packed


def test_the_check_fails_on_scalar_code():
    """With numba's loop and SLP vectorizers off the same count falls below the bound."""
    import os
    import subprocess
    import sys

    code = (
        "import re, numpy as np, numba as nb\n"
        "from releq_gym.mechanics import kernels\n"
        "from releq_gym.systems import satellite\n"
        "s = satellite()\n"
        "f = nb.njit(fastmath=kernels.FAST, error_model='numpy')(kernels._integrate_so3.py_func)\n"
        "f(s.inertia, s.inertia_inv, np.zeros(kernels.ROWS_3['WIDTH'] * kernels.BLOCK), kernels.BLOCK, 0.05, 2)\n"
        "asm = chr(10).join(f.inspect_asm().values())\n"
        r"print(len(re.findall(r'\bv(?:fn?m(?:add|sub)\d{3}pd|mulpd)\b', asm)))"
    )
    env = dict(os.environ, NUMBA_LOOP_VECTORIZE="0", NUMBA_SLP_VECTORIZE="0")
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert int(out.stdout.strip()) < 100
