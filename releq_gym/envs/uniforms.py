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
* The address of numpy's ``next_double`` for PCG64 differs between processes, so it is not
  compiled in: the compiled code takes it as an argument (:data:`NEXT_DOUBLE`) and calls through
  it (:func:`call_double`), and can be cached on disk like every other kernel.
* It bypasses the ``Generator``'s lock: the vector environment is not meant to be stepped while
  another thread draws from one of its sub-environments' generators.
"""

from __future__ import annotations

import ctypes

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from .._numba import nb

__all__ = ["NEXT_DOUBLE", "call_double", "draw_rows", "state_address"]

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


#: The address of numpy's C function ``double next_double(void *state)`` for PCG64 in this
#: process (the ``function`` argument of :func:`draw_rows` and the vector kernels).
NEXT_DOUBLE = np.uint64(_bitgen_words(np.random.PCG64())[1])


def state_address(rng: np.random.Generator) -> int:
    """The address of ``rng``'s PCG64 state for :func:`draw_rows`, or 0 when its bit generator is
    not PCG64 (then draw with ``rng`` itself). ``rng`` must stay alive while the address is used
    (the vector environment holds its generators)."""
    state, next_double = _bitgen_words(rng.bit_generator)
    return state if next_double == int(NEXT_DOUBLE) else 0


@intrinsic
def call_double(typingctx, function, state):  # noqa: ANN001, ANN201, ARG001
    """``function(state)`` in compiled code: a call through the address ``function`` (uint64) of
    a C function ``double f(void *)``, with the address ``state`` (uint64) as its argument."""
    signature = types.float64(types.uint64, types.uint64)

    def codegen(context, builder, sig, args):  # noqa: ANN001, ANN202, ARG001
        fnty = ir.FunctionType(ir.DoubleType(), [ir.IntType(64)])
        pointer = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(pointer, [args[1]])

    return signature, codegen


@nb.njit(cache=True, nogil=True)
def draw_rows(function, addresses, rows, out):  # noqa: ANN001, ANN201
    """``out[k] = (rng.random(), rng.random())`` for the generator of row ``rows[k]``, whose state
    address (:func:`state_address`, nonzero) is ``addresses[rows[k]]``, in order; ``function``
    is :data:`NEXT_DOUBLE`."""
    for k in range(rows.shape[0]):
        address = addresses[rows[k]]
        out[k, 0] = call_double(function, address)  # type: ignore[call-arg]
        out[k, 1] = call_double(function, address)
