"""gamma = 0.01 at the paper's packing on 128^2 (92 cells), patch 53, phi_max 2.5: run until a cell reaches its patch
edge, then look at that cell's phi just before: one stretched body or two pieces?"""
import sys, time
import numpy as np
sys.path.insert(0, "/work/main/scripts/figures")
import common
from warpcell.errors import StabilityError
from scipy import ndimage

zeta, dt, t_max = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
args = common.parser("x").parse_args(["--size", "paper", "--lattice", "128", "--patch", "53", "--phi-max", "2.5",
                                      "--dt", str(dt)])
s = common.settings(args)
cfg = common.make_config(s, 0, zeta=zeta, gamma=0.01)
t0 = time.time()
sim = common.build(cfg)
print(f"N={cfg['N']} L={cfg['L']} relaxed in {time.time()-t0:.0f} s", flush=True)
chunk = round(20.0 / dt)
prev = sim.cell_fields(); t_prev = sim.time
while sim.time < t_max:
    try:
        sim.step(chunk)
    except StabilityError as e:
        print(f"stopped near t={sim.time:.1f}: {str(e)[:200]}", flush=True)
        i = e.cell
        phi = prev[i]
        lab, n = ndimage.label(phi > 0.5, structure=np.ones((3, 3)))  # periodic wrap ignored: report sizes
        sizes = sorted(ndimage.sum(np.ones_like(phi), lab, range(1, n + 1)), reverse=True)
        ys, xs = np.nonzero(phi > 0.05)
        print(f"cell {i} at t={t_prev:.0f} (last good): pieces above 0.5 = {n}, sizes {[int(v) for v in sizes[:4]]}, "
              f"max phi {phi.max():.2f}, area int phi^2 {np.sum(phi**2):.0f} (pi R^2 = {np.pi*64:.0f}), "
              f"extent of phi>0.05: {np.ptp(xs)+1} x {np.ptp(ys)+1} nodes", flush=True)
        np.save(f"/tmp/probe/cell_{zeta}_{dt}.npy", phi)
        break
    prev = sim.cell_fields(); t_prev = sim.time
    if round(sim.time) % 500 == 0:
        print(f"t={sim.time:.0f} ({time.time()-t0:.0f} s)", flush=True)
else:
    print(f"ran to t={sim.time:.0f} without a stop ({time.time()-t0:.0f} s)")
