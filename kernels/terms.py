"""Which terms of the model a kernel build compiles in.

A term whose coefficient is zero costs nothing: kernels are specialised on a ``Terms`` value with
``wp.static`` branches, so e.g. a passive scene never touches the nematic tensor.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class Terms:
    cahn_hilliard: bool = True  # gamma != 0
    area: bool = True  # mu != 0
    repulsion: bool = True  # kappa != 0 (also makes the pressure)
    active: bool = True  # zeta != 0
    alignment: bool = True  # K != 0 (torque tau)
    vorticity: bool = True  # J != 0 (torque omega, needs the tissue velocity)
    diagnostics: bool = False  # also accumulate sum(phi) and Q for output, whatever the scene needs

    @property
    def nematic(self) -> bool:
        """The tissue Q field is needed (active force, alignment torque, or output)."""
        return self.active or self.alignment or self.diagnostics

    @property
    def force(self) -> bool:
        """Cells feel a force (and move)."""
        return self.repulsion or self.active

    @property
    def torque(self) -> bool:
        """The alignment torque tau is computed (for the dynamics, or for output)."""
        return self.alignment or self.diagnostics

    @property
    def vorticity_torque(self) -> bool:
        """The tissue velocity and omega are computed: J != 0 with moving cells, or for output."""
        return (self.vorticity and self.force) or self.diagnostics


def module_options() -> dict:
    """Warp module options of a kernel build: no adjoint code (nothing here is differentiated; it would
    double the compile time), and no rewriting of atomics (deterministic mode is the lattice sums' own,
    ``kernels/accumulators.py``)."""
    import warp as wp

    return {"enable_backward": False, "deterministic": wp.DeterministicMode.NOT_GUARANTEED}


def launch_bounds(block: int, min_blocks: int):
    """CUDA ``__launch_bounds__`` of a patch kernel: ``block`` threads, and at least ``min_blocks`` blocks
    resident per SM (the compiler then caps the registers at 64K / (block min_blocks)); None with
    ``min_blocks = 0``, which leaves the registers to the compiler."""
    return (block, min_blocks) if min_blocks > 0 else None
