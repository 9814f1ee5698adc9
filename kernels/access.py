"""How patch kernels touch memory per node: loads, stores and vector reductions on contiguous flat arrays.

Warp's ``a[k]`` wraps a negative index and multiplies it by the array's run-time stride in 64 bits, about
six instructions per access; a corrector node makes a dozen accesses (~70 of its ~155 PTX instructions
were addressing). Every array a patch kernel indexes per node is flat and contiguous (``kernels/stencil.py``,
``warpcell.stepper.Stepper.flat``), so ``load`` and ``store`` use ``a.data[k]``: one address instruction,
the same on every device. Only such arrays may be passed to them (per-cell arrays, read once per block,
keep Warp's indexing).

The tissue sums (sum phi^2, sum phi^4, Qxx, Qxy) are one float4 field and the tissue velocity one float2
field, so a node's contribution is one vector. Warp's ``atomic_add`` on a vector makes one float atomic per
component; on Hopper (sm_90) and later ``add4``/``add2`` reduce a float32 site with one
``red.global.add.v4.f32``/``.v2.f32`` (one L2 operation instead of four), and ``store4``/``store2`` clear it
with one ``st.global.v4``/``.v2``. float64 and older GPUs add component by component; deterministic mode
keeps ``atomic_add``, which Warp rewrites into its ordered sort-and-reduce. ``load4``/``load2`` read a site
component by component: one ``ld.global.v4``/``.v2`` per site measured 2-3 % slower on an H100 (session 8,
docs/BENCHMARKS.md).
"""

import functools
from typing import Callable, NamedTuple

import warp as wp

_ELEMENT = "return a.data[k];"
_STORE = "a.data[k] = v;"

_VECTOR_STORE = """
#if defined(__CUDA_ARCH__)
    *reinterpret_cast<float{n}*>(a.data + k) = make_float{n}({fields});
#else
    a.data[k] = v;
#endif
"""

_RED = """
#if defined(__CUDA_ARCH__) && (__CUDA_ARCH__ >= 900)
    asm volatile("red.global.add.v{n}.f32 [%0], {{{regs}}};" :: "l"(a.data + k), {values} : "memory");
#else
    for (int c = 0; c < {n}; ++c)
        wp::atomic_add(&(a.data[k].c[c]), v.c[c]);
#endif
"""


def _vector_store(n: int) -> str:
    return _VECTOR_STORE.format(n=n, fields=", ".join(f"v.c[{j}]" for j in range(n)))


def _red(n: int) -> str:
    regs = ", ".join(f"%{j + 1}" for j in range(n))
    values = ", ".join(f'"f"(v.c[{j}])' for j in range(n))
    return _RED.format(n=n, regs=regs, values=values)


def _native_load(dtype, snippet: str):
    @wp.func_native(snippet)
    def load(a: wp.array(dtype=dtype), k: int) -> dtype: ...

    return load


def _native_write(dtype, snippet: str):
    """A store or a reduction of v into a[k]: the same signature, the snippet says which."""
    @wp.func_native(snippet)
    def write(a: wp.array(dtype=dtype), k: int, v: dtype): ...

    return write


def _warp_add(dtype):
    @wp.func
    def add(a: wp.array(dtype=dtype), k: int, v: dtype):
        wp.atomic_add(a, k, v)

    return add


class Access(NamedTuple):
    """a[k] (``load``, ``load2``, ``load4``: scalars, 2- and 4-vectors), a[k] = v (``store``, ``store2``,
    ``store4``) and a[k] += v, atomically (``add2``, ``add4``), for contiguous flat arrays of one scalar type."""

    load: Callable
    store: Callable
    load2: Callable
    load4: Callable
    store2: Callable
    store4: Callable
    add2: Callable
    add4: Callable


@functools.cache
def _loads_and_stores(scalar) -> tuple:
    """One set per scalar type, shared by every kernel build (deterministic mode changes only the reductions)."""
    vec2 = wp.types.vector(length=2, dtype=scalar)
    vec4 = wp.types.vector(length=4, dtype=scalar)
    single = scalar == wp.float32
    return (_native_load(scalar, _ELEMENT), _native_write(scalar, _STORE),
            _native_load(vec2, _ELEMENT), _native_load(vec4, _ELEMENT),
            _native_write(vec2, _vector_store(2) if single else _STORE),
            _native_write(vec4, _vector_store(4) if single else _STORE))


@functools.cache
def _reductions(scalar, deterministic: bool) -> tuple:
    vec2 = wp.types.vector(length=2, dtype=scalar)
    vec4 = wp.types.vector(length=4, dtype=scalar)
    if scalar == wp.float32 and not deterministic:
        return _native_write(vec2, _red(2)), _native_write(vec4, _red(4))
    return _warp_add(vec2), _warp_add(vec4)


def build(scalar, deterministic: bool = False) -> Access:
    return Access(*_loads_and_stores(scalar), *_reductions(scalar, bool(deterministic)))
