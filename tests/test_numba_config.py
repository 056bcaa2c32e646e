"""The vector-width setting of :mod:`releq_gym._numba`: what it sets, when it stays out of the
way, bad input named, and numbers that do not depend on the width (fresh processes: the setting
is made once per process, before numba's first compilation)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from releq_gym._numba import ENV_VAR


def _host_has_avx512() -> bool:
    import llvmlite.binding as ll

    return bool(ll.get_host_cpu_features().get("avx512f", False))


def _run(code: str, **env: str) -> subprocess.CompletedProcess[str]:
    environ = {k: v for k, v in os.environ.items() if k not in (ENV_VAR, "NUMBA_CPU_FEATURES")}
    environ.update(env)
    return subprocess.run(
        [sys.executable, "-c", code], env=environ, capture_output=True, text=True, timeout=600
    )


_REPORT = (
    "import json, numba\n"
    "from releq_gym._numba import vector_width\n"
    "from numba.core.registry import cpu_target\n"
    "numba.njit(lambda x: x + 1)(1)\n"
    "features = cpu_target.target_context.codegen()._tm_features\n"
    "print(json.dumps([vector_width(), '-prefer-256-bit' in features.split(',')]))\n"
)


@pytest.mark.skipif(not _host_has_avx512(), reason="needs a processor with AVX-512")
def test_default_prefers_512_bit_vectors_on_avx512():
    out = _run(_REPORT)
    assert out.returncode == 0, out.stderr
    width, prefer_512 = json.loads(out.stdout)
    assert width == "512-bit (AVX-512)"
    assert prefer_512


@pytest.mark.parametrize(
    ("env", "word"),
    [({ENV_VAR: "256"}, "256-bit preferred"), ({"NUMBA_CPU_FEATURES": "+sse2"}, "as NUMBA_")],
)
def test_opt_out_and_user_features_are_respected(env, word):
    out = _run(_REPORT, **env)
    assert out.returncode == 0, out.stderr
    width, prefer_512 = json.loads(out.stdout)
    assert word in width
    assert not prefer_512


def test_numba_in_use_before_import_is_left_alone():
    code = (
        "import numba\nnumba.njit(lambda x: x)(1)\n"
        "from numba.core.registry import cpu_target\n"
        "before = cpu_target.target_context.codegen()._tm_features\n"
        "from releq_gym._numba import vector_width\n"
        "print(vector_width())\n"
        "assert numba.config.CPU_FEATURES is None\n"
        "assert cpu_target.target_context.codegen()._tm_features == before\n"
    )
    out = _run(code)
    assert out.returncode == 0, out.stderr
    if _host_has_avx512():
        assert "in use before" in out.stdout


@pytest.mark.parametrize("value", ["1024", "wide", "-1"])
def test_bad_value_is_named(value):
    out = _run("import releq_gym.mechanics.kernels", **{ENV_VAR: value})
    assert out.returncode != 0
    assert ENV_VAR in out.stderr and repr(value) in out.stderr


_EPISODE = (
    "import hashlib, numpy as np, gymnasium as gym, releq_gym\n"
    "h = hashlib.sha256()\n"
    "for env_id in releq_gym.env_ids():\n"
    "    env = gym.make_vec(env_id, num_envs=67, vectorization_mode='vector_entry_point')\n"
    "    obs, _ = env.reset(seed=3)\n"
    "    env.action_space.seed(4)\n"
    "    for _ in range(150):\n"
    "        obs, r, te, tr, _ = env.step(env.action_space.sample())\n"
    "        for a in (obs, r, te, tr):\n"
    "            h.update(np.ascontiguousarray(a).tobytes())\n"
    "    h.update(env.unwrapped._state.tobytes())\n"
    "print(h.hexdigest())\n"
)


@pytest.mark.skipif(not _host_has_avx512(), reason="needs a processor with AVX-512")
def test_numbers_do_not_depend_on_the_width():
    """Every registered id, a batch of 67 (a full block and a partial one) over 150 steps with
    autoresets: observations, rewards, flags and the final state bit for bit at 256 and 512 bits
    (numba's cache keys its entries by the code generator's features, so each width runs its own
    machine code)."""
    digests = []
    for bits in ("256", "512"):
        out = _run(_EPISODE, **{ENV_VAR: bits})
        assert out.returncode == 0, out.stderr
        digests.append(out.stdout.strip())
    assert digests[0] == digests[1]
