"""How patch kernels read and write flat arrays per node: ``a.data[k]``.

Warp's ``a[k]`` wraps a negative index and multiplies it by the array's run-time stride in 64 bits, about
six instructions per access; a corrector node makes a dozen accesses (~70 of its ~155 PTX instructions
were addressing). Every array a patch kernel indexes per node is flat and contiguous (``kernels/stencil.py``,
``warpcell.stepper.Stepper.flat``), so ``load`` and ``store`` use ``a.data[k]``: one address instruction,
the same on every device. Only such arrays may be passed to them (per-cell arrays, read once per block,
keep Warp's indexing). The lattice accumulators, which nodes reduce into, build on these
(``kernels/accumulators.py``).
"""

import functools
from typing import Callable, NamedTuple

import warp as wp

ELEMENT = "return a.data[k];"
STORE = "a.data[k] = v;"


@functools.cache
def native_load(dtype, snippet: str = ELEMENT):
    """a[k] by ``snippet`` (C++ with the array ``a`` and index ``k``); one function per type and snippet."""
    @wp.func_native(snippet)
    def load(a: wp.array(dtype=dtype), k: int) -> dtype: ...

    return load


@functools.cache
def native_write(dtype, snippet: str = STORE):
    """A store (default) or a reduction of v into a[k]: the same signature, ``snippet`` says which."""
    @wp.func_native(snippet)
    def write(a: wp.array(dtype=dtype), k: int, v: dtype): ...

    return write


class Access(NamedTuple):
    """a[k] (``load``, ``load2``: scalars and 2-vectors) and a[k] = v (``store``) for contiguous flat arrays of one
    scalar type."""

    load: Callable
    store: Callable
    load2: Callable


@functools.cache
def build(scalar) -> Access:
    return Access(native_load(scalar), native_write(scalar), native_load(wp.types.vector(length=2, dtype=scalar)))
