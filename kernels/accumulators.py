"""The lattice accumulators: the tissue sums (sum phi^2, sum phi^4, Qxx, Qxy) and the tissue velocity (vx, vy), one
vector per site, and sum phi (output only), which the patch nodes of an evaluation reduce into and read back.

Two representations, one per build:

- *float* (the default): the scalar type itself. On Hopper (sm_90) and later a float32 site takes one
  ``red.global.add.v4.f32``/``.v2.f32`` (one L2 operation instead of four) and is cleared with one
  ``st.global.v4``/``.v2``; float64 and older GPUs add component by component. The GPU applies the reductions in
  any order, so the sums differ in their last bits from run to run.
- *fixed point* (``numerics.deterministic``): int64 multiples of 2^-FRACTION_BITS[scalar]. Each node's contribution
  is rounded to that grid, and integer addition is associative, so a site's sum is the same in whatever order the
  nodes arrive: bit-identical reruns and restarts on every device, whichever block serves which cell. float32
  keeps 32 fraction bits (resolution 2.3e-10, range +-2.1e9: finer than float32's own rounding of any sum above
  4e-3); float64 keeps 44 (5.7e-14, range +-5.2e5). On CUDA each component is one ``red.global.add.u64`` on the
  flat array: Warp's ``atomic_add``, with its strided index, took Heun's corrector from 64 registers to 72.

Reads return the scalar type in both, so the kernels that use the sums are the same source. ``decode`` reads a
copy on the host. Sites are read component by component: one ``ld.global.v4``/``.v2`` per site measured 2-3 %
slower on an H100 (session 8, docs/BENCHMARKS.md).
"""

import functools
from typing import Callable, NamedTuple

import numpy as np
import warp as wp

from .access import STORE, native_load, native_write

FRACTION_BITS = {wp.float32: 32, wp.float64: 44}

_VECTOR_STORE = """
#if defined(__CUDA_ARCH__)
    *reinterpret_cast<float{n}*>(a.data + k) = make_float{n}({fields});
#else
    a.data[k] = v;
#endif
"""

_REDUCE = """
#if {device}
{reduce}
#else
    for (int c = 0; c < {n}; ++c)
        wp::atomic_add(&(a.data[k].c[c]), v.c[c]);
#endif
"""


def _vector_store(n: int) -> str:
    return _VECTOR_STORE.format(n=n, fields=", ".join(f"v.c[{j}]" for j in range(n)))


def _red(n: int) -> str:
    """a[k] += v for a float32 n-vector: one ``red.global.add.v{n}.f32`` on Hopper and later, else per component."""
    regs = ", ".join(f"%{j + 1}" for j in range(n))
    values = ", ".join(f'"f"(v.c[{j}])' for j in range(n))
    reduce = (f'    asm volatile("red.global.add.v{n}.f32 [%0], {{{regs}}};" :: "l"(a.data + k), {values} : '
              '"memory");')
    return _REDUCE.format(device="defined(__CUDA_ARCH__) && (__CUDA_ARCH__ >= 900)", reduce=reduce, n=n)


def _integer_red(n: int) -> str:
    """a[k] += v for an int64 n-vector: one ``red.global.add.u64`` per component on CUDA."""
    reduce = (f"    for (int c = 0; c < {n}; ++c)\n"
              '        asm volatile("red.global.add.u64 [%0], %1;" :: "l"(a.data[k].c + c), "l"(v.c[c]) : "memory");')
    return _REDUCE.format(device="defined(__CUDA_ARCH__)", reduce=reduce, n=n)


def _warp_add(dtype):
    @wp.func
    def add(a: wp.array(dtype=dtype), k: int, v: dtype):
        wp.atomic_add(a, k, v)

    return add


class Accumulators(NamedTuple):
    """The element types of the lattice fields (``sums``, ``velocity``, ``sum_phi``) and, at flat site k of such a
    contiguous array: ``load4``/``load2`` (the site as scalar vectors), ``clear4``/``clear2``/``clear`` (zero it) and
    ``add4``/``add2``/``add`` (reduce a scalar vector or scalar into it, atomically)."""

    sums: type
    velocity: type
    sum_phi: type
    load4: Callable
    load2: Callable
    clear4: Callable
    clear2: Callable
    clear: Callable
    add4: Callable
    add2: Callable
    add: Callable


@functools.cache
def build(scalar, fixed_point: bool = False) -> Accumulators:
    return _fixed(scalar) if fixed_point else _float(scalar)


def _float(scalar) -> Accumulators:
    vec2 = wp.types.vector(length=2, dtype=scalar)
    vec4 = wp.types.vector(length=4, dtype=scalar)
    single = scalar == wp.float32
    store2, store4, store = (native_write(vec2, _vector_store(2) if single else STORE),
                             native_write(vec4, _vector_store(4) if single else STORE), native_write(scalar))

    @wp.func
    def clear4(a: wp.array(dtype=vec4), k: int):
        store4(a, k, vec4())

    @wp.func
    def clear2(a: wp.array(dtype=vec2), k: int):
        store2(a, k, vec2())

    @wp.func
    def clear(a: wp.array(dtype=scalar), k: int):
        store(a, k, scalar(0.0))

    add2, add4 = (native_write(vec2, _red(2)), native_write(vec4, _red(4))) if single else (_warp_add(vec2),
                                                                                               _warp_add(vec4))
    return Accumulators(vec4, vec2, scalar, native_load(vec4), native_load(vec2), clear4, clear2, clear, add4, add2,
                        _warp_add(scalar))


def _fixed(scalar) -> Accumulators:
    vec2 = wp.types.vector(length=2, dtype=scalar)
    vec4 = wp.types.vector(length=4, dtype=scalar)
    fixed2 = wp.types.vector(length=2, dtype=wp.int64)
    fixed4 = wp.types.vector(length=4, dtype=wp.int64)
    scale = float(2 ** FRACTION_BITS[scalar])
    unit = 1.0 / scale
    element4, element2, store4, store2 = (native_load(fixed4), native_load(fixed2), native_write(fixed4),
                                          native_write(fixed2))
    store = native_write(wp.int64)
    red4, red2 = native_write(fixed4, _integer_red(4)), native_write(fixed2, _integer_red(2))

    @wp.func
    def to_fixed(x: scalar) -> wp.int64:
        """x rounded to the grid: the same integer for the same x on every device."""
        return wp.int64(wp.round(x * scalar(scale)))

    @wp.func
    def to_scalar(n: wp.int64) -> scalar:
        return scalar(n) * scalar(unit)

    @wp.func
    def load4(a: wp.array(dtype=fixed4), k: int) -> vec4:
        q = element4(a, k)
        return vec4(to_scalar(q[0]), to_scalar(q[1]), to_scalar(q[2]), to_scalar(q[3]))

    @wp.func
    def load2(a: wp.array(dtype=fixed2), k: int) -> vec2:
        q = element2(a, k)
        return vec2(to_scalar(q[0]), to_scalar(q[1]))

    @wp.func
    def clear4(a: wp.array(dtype=fixed4), k: int):
        store4(a, k, fixed4())

    @wp.func
    def clear2(a: wp.array(dtype=fixed2), k: int):
        store2(a, k, fixed2())

    @wp.func
    def clear(a: wp.array(dtype=wp.int64), k: int):
        store(a, k, wp.int64(0))

    @wp.func
    def add4(a: wp.array(dtype=fixed4), k: int, v: vec4):
        red4(a, k, fixed4(to_fixed(v[0]), to_fixed(v[1]), to_fixed(v[2]), to_fixed(v[3])))

    @wp.func
    def add2(a: wp.array(dtype=fixed2), k: int, v: vec2):
        red2(a, k, fixed2(to_fixed(v[0]), to_fixed(v[1])))

    @wp.func
    def add(a: wp.array(dtype=wp.int64), k: int, v: scalar):
        wp.atomic_add(a, k, to_fixed(v))

    return Accumulators(fixed4, fixed2, wp.int64, load4, load2, clear4, clear2, clear, add4, add2, add)


def decode(values: np.ndarray, scalar) -> np.ndarray:
    """A host copy of a lattice field as the scalar type's numbers (fixed point: n 2^-FRACTION_BITS)."""
    dtype = np.dtype(wp.dtype_to_numpy(scalar))
    if values.dtype.kind == "f":
        return values.astype(dtype, copy=False)
    return values.astype(dtype) * dtype.type(2.0 ** -FRACTION_BITS[scalar])  # as the kernels' load: one rounding
