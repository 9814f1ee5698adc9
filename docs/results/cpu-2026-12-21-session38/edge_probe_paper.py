"""(session 38 CPU probe, one core, killed by timeout 3600) gamma = 0.01 at the paper's scene (896 cells on 400^2), patch 53, phi_max 2.5, Heun at dt: run until the monitor
stops it; for a patch-edge stop, look at that cell's patch: one stretched body, or pieces?"""
import sys, time
import numpy as np
from scipy import ndimage
sys.path.insert(0, "/work/main/scripts/figures")
import common  # noqa: E402
from warpcell.errors import StabilityError  # noqa: E402

zeta, dt, t_max = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
s = common.settings(common.parser("x").parse_args(["--size", "paper", "--patch", "53", "--phi-max", "2.5",
                                                   "--dt", str(dt)]))
cfg = common.make_config(s, 0, zeta=zeta, gamma=0.01)
t0 = time.time()
sim = common.build(cfg)
print(f"N={cfg['N']} L={cfg['L']} P={cfg['patch']} relaxed in {time.time() - t0:.0f} s", flush=True)
chunk = round(10.0 / dt)
while sim.time < t_max:
    try:
        sim.step(chunk)
    except StabilityError as e:
        print(f"stopped near t={sim.time:.1f}: {str(e)[:220]}", flush=True)
        phi = sim.state.phi.numpy()[e.cell]
        P = phi.shape[-1]
        lab, n = ndimage.label(phi > 0.5, structure=np.ones((3, 3)))
        sizes = sorted(ndimage.sum(np.ones_like(phi), lab, range(1, n + 1)), reverse=True)
        ys, xs = np.nonzero(phi > 0.05)
        edge = np.concatenate([phi[0], phi[-1], phi[:, 0], phi[:, -1]])
        print(f"cell {e.cell}: pieces above 0.5 = {n}, their sizes {[int(v) for v in sizes[:4]]} nodes; "
              f"max phi {phi.max():.2f}; area sum phi^2 {np.sum(phi ** 2):.0f} (pi R^2 = {np.pi * 64:.0f}); "
              f"phi > 0.05 spans {np.ptp(xs) + 1} x {np.ptp(ys) + 1} of {P} x {P}; max at the edge {edge.max():.4f}",
              flush=True)
        np.save(f"/tmp/probe/paper_cell_{zeta}_{dt}.npy", phi)
        break
    if round(sim.time) % 100 == 0:
        print(f"t={sim.time:.0f} ({time.time() - t0:.0f} s)", flush=True)
else:
    print(f"ran to t={sim.time:.0f} without a stop ({time.time() - t0:.0f} s)")
