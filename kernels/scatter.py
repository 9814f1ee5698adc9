"""Adding a vector into a lattice field, and reading one, in one memory operation per patch node.

The tissue sums (sum phi^2, sum phi^4, Qxx, Qxy) are one float4 field and the tissue velocity one
float2 field, so a node's contribution is one vector. Warp's ``atomic_add`` on a vector makes one
float atomic per component; Hopper (sm_90) reduces a float2 or float4 into global memory in one
instruction (``red.global.add.v4.f32``), one L2 operation instead of four. That path is taken for
float32 on CUDA sm_90 and later; float64, older GPUs and the CPU (whose launches are serial) add
component by component, and deterministic mode keeps ``atomic_add``, which Warp rewrites into its
ordered sort-and-reduce. Warp also reads a vector component by component (four loads of one 16-byte
site); ``build_load`` reads a float32 site in one ``ld.global.v4`` / ``.v2``.
"""

import functools

import warp as wp

_RED = """
#if defined(__CUDA_ARCH__) && (__CUDA_ARCH__ >= 900)
    float* p = reinterpret_cast<float*>(wp::address(a, k));
    asm volatile("red.global.add.v{n}.f32 [%0], {{{regs}}};" :: "l"(p), {values} : "memory");
#else
    wp::vec_t<{n}, float>* p = wp::address(a, k);
    for (int c = 0; c < {n}; ++c)
        wp::atomic_add(&(p->c[c]), v.c[c]);
#endif
"""


def _red(n: int) -> str:
    regs = ", ".join(f"%{j + 1}" for j in range(n))
    values = ", ".join(f'"f"(v.c[{j}])' for j in range(n))
    return _RED.format(n=n, regs=regs, values=values)


@wp.func_native(_red(4))
def _red4(a: wp.array(dtype=wp.vec4f), k: int, v: wp.vec4f): ...


@wp.func_native(_red(2))
def _red2(a: wp.array(dtype=wp.vec2f), k: int, v: wp.vec2f): ...


_LOAD = """
#if defined(__CUDA_ARCH__)
    const float{n} q = *reinterpret_cast<const float{n}*>(wp::address(a, k));
    return wp::vec_t<{n}, float>({fields});
#else
    return *wp::address(a, k);
#endif
"""


@wp.func_native(_LOAD.format(n=4, fields="q.x, q.y, q.z, q.w"))
def _load4(a: wp.array(dtype=wp.vec4f), k: int) -> wp.vec4f: ...


@wp.func_native(_LOAD.format(n=2, fields="q.x, q.y"))
def _load2(a: wp.array(dtype=wp.vec2f), k: int) -> wp.vec2f: ...


@functools.cache
def build_load(scalar):
    """load4(a, k), load2(a, k) = a[k] for lattice fields of 4- and 2-vectors: one vector load for float32
    on CUDA (Warp's own indexing loads a vector component by component)."""
    if scalar == wp.float32:
        return _load4, _load2
    vec4 = wp.types.vector(length=4, dtype=scalar)
    vec2 = wp.types.vector(length=2, dtype=scalar)

    @wp.func
    def load4(a: wp.array(dtype=vec4), k: int) -> vec4:
        return a[k]

    @wp.func
    def load2(a: wp.array(dtype=vec2), k: int) -> vec2:
        return a[k]

    return load4, load2


@functools.cache
def build(scalar, deterministic: bool):
    """add4(a, k, v), add2(a, k, v): a[k] += v, atomically, for 4- and 2-vectors of ``scalar``."""
    if scalar == wp.float32 and not deterministic:
        return _red4, _red2
    vec4 = wp.types.vector(length=4, dtype=scalar)
    vec2 = wp.types.vector(length=2, dtype=scalar)

    @wp.func
    def add4(a: wp.array(dtype=vec4), k: int, v: vec4):
        wp.atomic_add(a, k, v)

    @wp.func
    def add2(a: wp.array(dtype=vec2), k: int, v: vec2):
        wp.atomic_add(a, k, v)

    return add4, add2
