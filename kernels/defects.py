"""Topological defects of the tissue director on the device: the periodic box average of Q, the winding of every
plaquette and each defect's orientation, the discrete steps of ``warpcell.analysis.topology`` (MODEL.md §8).

Why on the device: a paper-size Fig. 5 run finds the defects of 7 500 frames of 400², and on the host each frame
took about 29 ms (two FFTs of the lattice, its winding and its gradients), 96 % of the run. Here the lattice never
leaves the device; only the list of defects comes back. float64 throughout, as on the host: the analysis is not
where the time goes, and the winding and the orientation then agree with the host's to rounding.
"""

import warp as wp

HALF_PI = wp.constant(wp.float64(1.5707963267948966))
PI = wp.constant(wp.float64(3.141592653589793))


@wp.func
def _box_weight(d: int, h: int, even: int, inv_width: wp.float64):
    """The weight of offset d in a box of ``width`` nodes: half at both ends of an even width, which keeps it
    centred on the node (``analysis.coarse._box_kernel_hat``)."""
    w = inv_width
    if even != 0 and (d == h or d == -h):
        w = wp.float64(0.5) * inv_width
    return w


@wp.kernel
def box_average(src: wp.array2d(dtype=wp.vec2d), axis: int, h: int, even: int, inv_width: wp.float64,
                dst: wp.array2d(dtype=wp.vec2d)):
    """One site (y, x) of the box average along ``axis`` (0: y, 1: x), periodic; offsets that wrap onto one node
    count each time, as on the host."""
    y, x = wp.tid()
    ly = src.shape[0]
    lx = src.shape[1]
    acc = wp.vec2d()
    for d in range(-h, h + 1):
        w = _box_weight(d, h, even, inv_width)
        if axis == 0:
            acc += w * src[(y + d + ly) % ly, x]
        else:
            acc += w * src[y, (x + d + lx) % lx]
    dst[y, x] = acc


@wp.func
def _angle(q: wp.array2d(dtype=wp.vec2d), y: int, x: int):
    """The director angle θ = ½ atan2(Qxy, Qxx) at node (y, x), periodic."""
    ly = q.shape[0]
    lx = q.shape[1]
    v = q[(y + ly) % ly, (x + lx) % lx]
    return wp.float64(0.5) * wp.atan2(v[1], v[0])


@wp.func
def _wrap_half_pi(d: wp.float64):
    """A director-angle step wrapped into (-π/2, π/2] (n ≡ -n), as numpy's floor modulo does it."""
    a = HALF_PI - d
    return HALF_PI - (a - PI * wp.floor(a / PI))


@wp.func
def _unit_tensor(q: wp.array2d(dtype=wp.vec2d), y: int, x: int):
    """(cos 2θ, sin 2θ) at node (y, x): the director pattern without the magnitude of Q."""
    t = wp.float64(2.0) * _angle(q, y, x)
    return wp.vec2d(wp.cos(t), wp.sin(t))


@wp.kernel
def find_defects(q: wp.array2d(dtype=wp.vec2d), count: wp.array(dtype=wp.int32), site_y: wp.array(dtype=wp.int32),
                 site_x: wp.array(dtype=wp.int32), charge: wp.array(dtype=wp.float64),
                 psi: wp.array(dtype=wp.float64)):
    """One plaquette (y, x) → (x+1) → (y+1, x+1) → (y+1): its charge from the winding of θ, and where it is not 0,
    a slot of the list with its orientation ψ = (k/(1-k)) atan2(Σ(k ∂xQxy - ∂yQxx), Σ(∂xQxx + k ∂yQxy)) over the
    4x4 nodes centred on it. Slots come in any order; the list holds the first ``site_y.shape[0]``, and ``count``
    says how many there were."""
    y, x = wp.tid()
    t00 = _angle(q, y, x)
    t10 = _angle(q, y, x + 1)
    t01 = _angle(q, y + 1, x)
    t11 = _angle(q, y + 1, x + 1)
    total = _wrap_half_pi(t10 - t00) + _wrap_half_pi(t11 - t10) - _wrap_half_pi(t11 - t01) - _wrap_half_pi(t01 - t00)
    k = wp.round(total / PI) * wp.float64(0.5)
    if k == wp.float64(0.0):
        return
    num = wp.float64(0.0)
    den = wp.float64(0.0)
    for oy in range(-1, 3):
        for ox in range(-1, 3):
            gx = wp.float64(0.5) * (_unit_tensor(q, y + oy, x + ox + 1) - _unit_tensor(q, y + oy, x + ox - 1))
            gy = wp.float64(0.5) * (_unit_tensor(q, y + oy + 1, x + ox) - _unit_tensor(q, y + oy - 1, x + ox))
            num += k * gx[1] - gy[0]
            den += gx[0] + k * gy[1]
    slot = wp.atomic_add(count, 0, 1)
    if slot < site_y.shape[0]:
        site_y[slot] = y
        site_x[slot] = x
        charge[slot] = k
        psi[slot] = (k / (wp.float64(1.0) - k)) * wp.atan2(num, den)
