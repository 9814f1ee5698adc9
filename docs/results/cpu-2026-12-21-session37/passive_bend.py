"""Session 37's CPU probe of Fig. 4b's passive bend growth at the paper size (docs/FIGURES.md, Fig. 4b).

One extensile run at zeta = 0.001 x xi K/(3RJ) (K = 2e-5, J = 4e-3, so zeta = 2.1e-7: no activity to speak of) on the
paper's scene, sampled every 10 time units for 2 000, with the bend b and splay s at widths 12 and 24 from the same
frames, and sigma = d ln b / dt fitted as fig4 does (t >= 600, before the first defect). Width and relaxation are two
of the four ways the paper size differs from session 36's 400² runs (which gave sigma(zeta ~ 0) < 0):

    PYTHONPATH=. python docs/results/cpu-2026-12-21-session37/passive_bend.py --t-relax 200   # the paper size's
    PYTHONPATH=. python docs/results/cpu-2026-12-21-session37/passive_bend.py --t-relax 100   # the small size's
"""

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "scripts" / "figures"))
import common  # noqa: E402
import fig4_activity_threshold as fig4  # noqa: E402

from warpcell import analysis as wa  # noqa: E402


def sample(sim, fields, cells, cfg):
    out = {}
    for w in (12, 24):
        out[f"b{w}"], out[f"s{w}"] = wa.bend_splay(fields["Qxx"], fields["Qxy"], w)
        out[f"n{w}"] = len(wa.defects(fields["Qxx"], fields["Qxy"], w))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-relax", type=float, default=200.0)
    ap.add_argument("--t-run", type=float, default=2000.0)
    ap.add_argument("--patch", type=int, default=49)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    args = common.parser("x").parse_args(["--size", "paper", "--t-relax", str(a.t_relax), "--t-run", str(a.t_run),
                                          "--patch", str(a.patch), "--sample-every", "10", "--seed", str(a.seed)])
    s = common.settings(args)
    K, J = 2e-5, 4e-3
    cfg = common.make_config(s, 0, zeta=0.001 * fig4.zeta_c_linear(K, J), gamma=0.05, K=K, J=J)
    r = common.run_one((cfg, sample))
    print(f"t_relax={a.t_relax:g} patch={a.patch} seed={a.seed}: {r['status']}, {r['wall']:.0f} s")
    t = np.asarray(r["t"])
    for w in (12, 24):
        rw = dict(r, samples=[dict(b=x[f"b{w}"], s=x[f"s{w}"], n_defects=x[f"n{w}"]) for x in r["samples"]])
        b = [x[f"b{w}"] for x in r["samples"]]
        marks = (0.0, 0.3 * a.t_run, 0.5 * a.t_run, a.t_run)
        print(f"  width {w}: sigma = {fig4.growth_rate(rw):+.3e}; b at t = {', '.join(f'{m:g}' for m in marks)}: "
              + " ".join(f"{b[int(np.argmin(abs(t - tt)))]:.3g}" for tt in marks))


if __name__ == "__main__":
    main()
