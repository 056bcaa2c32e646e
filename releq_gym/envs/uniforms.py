"""Uniform draws from many sub-environments' generators in one compiled call.

Each sub-environment of a vector environment has its own ``np_random`` (as the environments of a
``SyncVectorEnv`` do), so an autoreset of ``k`` rows draws from ``k`` generators. Called from
Python, that is one ``rng.random(...)`` call per generator, which costs more than the compiled
reset of its row. This module takes numpy's documented route for compiled code ("Extending via Numba"
in numpy's ``random`` documentation): the bit generator's C function ``next_double`` called on its
state, the function ``Generator.random`` itself calls for float64. The draws, and the generators'
states after them, are those of ``rng.random()`` called in the same order, bit for bit
(``tests/test_envs_uniforms.py``).

* Only PCG64, the bit generator of ``gymnasium.utils.seeding.np_random``: :func:`state_address`
  returns 0 for any other (its next_double is another function), and the caller then draws in
  Python.
* The compiled function holds the address of numpy's ``next_double`` for PCG64, which differs
  between processes, so it is compiled in each process (``cache=False``)
  instead of being cached on disk: :func:`warm_up`, which the vector environment calls when it is
  made, so that the first autoreset does not pay it (the single environment never does).
* It bypasses the ``Generator``'s lock: the vector environment is not meant to be stepped while
  another thread draws from one of its sub-environments' generators.
"""

from __future__ import annotations

import ctypes

import numpy as np

from .._numba import nb

__all__ = ["draw_pairs", "state_address", "warm_up"]

_CAPSULE_POINTER = ctypes.pythonapi.PyCapsule_GetPointer
_CAPSULE_POINTER.restype = ctypes.c_void_p
_CAPSULE_POINTER.argtypes = [ctypes.py_object, ctypes.c_char_p]


def _bitgen_words(bit_generator: np.random.BitGenerator) -> tuple[int, int]:
    """``(state, next_double)`` of the bit generator's C struct ``bitgen_t`` (numpy's public C
    API, ``numpy/random/bitgen.h``: ``state``, ``next_uint64``, ``next_uint32``, ``next_double``,
    ``next_raw``), read through its capsule; unlike ``bit_generator.ctypes`` this caches nothing
    on the generator (hundreds of bytes per sub-environment)."""
    pointer = _CAPSULE_POINTER(bit_generator.capsule, b"BitGenerator")
    words = ctypes.cast(pointer, ctypes.POINTER(ctypes.c_void_p))
    return words[0] or 0, words[3] or 0


_NEXT_DOUBLE_ADDRESS = _bitgen_words(np.random.PCG64())[1]
# the same C function, typed to take the state's address as an integer (numba calls it directly)
_NEXT_DOUBLE = ctypes.CFUNCTYPE(ctypes.c_double, ctypes.c_uint64)(_NEXT_DOUBLE_ADDRESS)


def state_address(rng: np.random.Generator) -> int:
    """The address of ``rng``'s PCG64 state for :func:`draw_pairs`, or 0 when its bit generator is
    not PCG64 (then draw with ``rng`` itself). ``rng`` must stay alive while the address is used
    (the vector environment holds its generators)."""
    state, next_double = _bitgen_words(rng.bit_generator)
    return state if next_double == _NEXT_DOUBLE_ADDRESS else 0


@nb.njit(cache=False, nogil=True)
def draw_pairs(addresses, out):  # noqa: ANN001, ANN201
    """``out[k] = (rng_k.random(), rng_k.random())`` for the generators whose state addresses
    (:func:`state_address`, all nonzero) are ``addresses[k]``, in order."""
    for k in range(addresses.shape[0]):
        address = addresses[k]
        out[k, 0] = _NEXT_DOUBLE(address)
        out[k, 1] = _NEXT_DOUBLE(address)


def warm_up() -> None:
    """Compile :func:`draw_pairs` for the vector environment's argument types, once per
    process."""
    draw_pairs(np.zeros(0, dtype=np.uint64), np.zeros((0, 2)))
