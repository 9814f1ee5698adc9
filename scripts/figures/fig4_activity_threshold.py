"""Paper Fig. 4: activity threshold of the bend/splay instabilities.

(a) bend b and splay s at the end of the run (mean over the last third of the samples, then
mean +- std over replicas) against zeta, gamma = 0.05. (b) critical activity zeta_c against K
(J fixed) and against J (K fixed). zeta_c is measured from the linear growth rate: for each
(K, J) and each extensile zeta, sigma = d ln b / dt fitted over the samples with t >= 0.3 t_run
and no defect yet; zeta_c is the zero of the straight line sigma(zeta). sigma is linear in zeta
only near the threshold, so each (K, J) is run at the same multiples of its linear-stability
estimate (MODEL.md §8 with l = lambda: xi K / (3 R J)), a few of them below and above the zero.
(The paper instead reads the onset of b, s >= 100 after 10 000 steps at width 24; that needs
the paper size.) Dashed lines: zeta_c proportional to K and to 1/J through the middle point;
dotted: the linear-stability estimate.

    PYTHONPATH=. python scripts/figures/fig4_activity_threshold.py --size small --out docs/figures

--panels, --Ks, --Js, --K0 and --multiples pick a subset, e.g. the box-size checks of docs/FIGURES.md:

    ... --size small --lattice 128 --panels b --Ks 1e-4,4e-4 --Js 4e-3
    ... --size small --lattice 128 --panels b --Ks '' --K0 1e-4 --Js 2e-3,4e-3,8e-3
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

from warpcell import analysis as wa  # noqa: E402

# zeta_c_multiples: the zetas of panel (b), as multiples of each (K, J)'s zeta_c_linear; t_c: their run length
OVERRIDES = {
    "tiny": dict(t_run=20.0, sample_every=5.0, zetas=[0.01, -0.01], Ks=[2e-5], Js=[4e-3],
                 zeta_c_multiples=[50.0, 100.0], t_c=20.0),
    "small": dict(t_run=300.0, sample_every=10.0, zetas=[0.0025, 0.005, 0.01, 0.02, -0.0025, -0.005, -0.01, -0.02],
                  Ks=[2e-5, 1e-4, 4e-4], Js=[2e-3, 4e-3, 8e-3], zeta_c_multiples=[1.0, 2.0, 4.0, 8.0], t_c=1500.0),
    "paper": dict(t_run=10000.0, sample_every=50.0,
                  zetas=[3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 8e-2, -3e-4, -1e-3, -3e-3, -1e-2, -3e-2, -8e-2],
                  Ks=[1e-5, 2e-5, 4e-5, 8e-5], Js=[2e-3, 4e-3, 8e-3, 1.6e-2], zeta_c_multiples=[1.0, 2.0, 4.0, 8.0],
                  t_c=2000.0),
}


def zeta_c_linear(K: float, J: float) -> float:
    """The linear-stability threshold xi K / (3 R J) of MODEL.md §8, with l = lambda."""
    m = common.BASE_MODEL
    return m["xi"] * K / (3.0 * m["R"] * J)


def sample(sim, fields, cells, cfg):
    b, s = wa.bend_splay(fields["Qxx"], fields["Qxy"], cfg["width"])
    return dict(b=b, s=s, n_defects=len(wa.defects(fields["Qxx"], fields["Qxy"], cfg["width"])))


def growth_rate(r):
    """Slope of ln(b) (extensile) or ln(s) (contractile) over t >= 0.3 t_run before the first defect."""
    key = "b" if r["cfg"]["model"]["zeta"] > 0 else "s"
    t = np.asarray(r["t"])
    v = np.array([smp[key] for smp in r["samples"]])
    nd = np.array([smp["n_defects"] for smp in r["samples"]])
    first = np.flatnonzero(nd > 0)
    end = first[0] if first.size else len(t)
    keep = (t >= 0.3 * r["cfg"]["t_run"]) & (np.arange(len(t)) < end) & (v > 0)
    if keep.sum() < 3:
        keep = (np.arange(len(t)) < end) & (v > 0) & (t > 0)
    if keep.sum() < 2:
        return np.nan
    return float(np.polyfit(t[keep], np.log(v[keep]), 1)[0])


def zeta_c_of(points):
    """Zero of the least-squares line sigma(zeta) through (zeta, sigma) points."""
    p = [(z, g) for z, g in points if np.isfinite(g)]
    if len(p) < 2:
        return np.nan
    a, c = np.polyfit([z for z, _ in p], [g for _, g in p], 1)
    return float(-c / a) if a > 0 else np.nan


def main(argv=None):
    p = common.parser(__doc__.splitlines()[0])
    p.add_argument("--panels", choices=["ab", "a", "b"], default="ab", help="which panels' runs to make (default ab)")
    p.add_argument("--Ks", type=common.floats, default=None,
                   help="panel (b)'s K values, at J = 4e-3 x j-factor (default by size)")
    p.add_argument("--Js", type=common.floats, default=None,
                   help="panel (b)'s J values before j-factor, at K = --K0 (default by size)")
    p.add_argument("--K0", type=float, default=common.BASE_MODEL["K"],
                   help="K of panel (b)'s J sweep (default 2e-5, the paper's)")
    p.add_argument("--multiples", type=common.floats, default=None,
                   help="panel (b)'s zetas as multiples of each (K, J)'s xi K/(3RJ) (default by size)")
    args = p.parse_args(argv)
    s = common.settings(args, OVERRIDES, options=(("Ks", "Ks"), ("Js", "Js"), ("zeta_c_multiples", "multiples")))
    out = common.outdir(s)
    print(common.describe(s))
    K0, J0 = args.K0, common.J_PAPER * s["j_factor"]
    runs_a = ([common.make_config(s, r, zeta=z, gamma=0.05) for z in s["zetas"] for r in range(s["replicas"])]
              if "a" in args.panels else [])
    Js = [j * s["j_factor"] for j in s["Js"]]
    pairs = [(k, J0) for k in s["Ks"]] + [(K0, j) for j in Js if not np.isclose(j, J0) or K0 not in s["Ks"]]
    s_c = dict(s, t_run=s["t_c"])
    runs_c = ([common.make_config(s_c, r, zeta=z, gamma=0.05, K=k, J=j)
               for (k, j) in pairs for z in (f * zeta_c_linear(k, j) for f in s["zeta_c_multiples"])
               for r in range(s["replicas"])]
              if "b" in args.panels else [])
    res = common.run_sweep(runs_a + runs_c, sample, s["jobs"], runs_dir=s["runs_dir"])
    res_a, res_c = common.started(res[:len(runs_a)]), common.started(res[len(runs_a):])

    rows = []
    per_zeta = {}
    for r in res_a:
        z = r["cfg"]["model"]["zeta"]
        n = len(r["samples"])
        tail = r["samples"][n - max(1, n // 3):]
        b, sp = float(np.mean([x["b"] for x in tail])), float(np.mean([x["s"] for x in tail]))
        per_zeta.setdefault(z, []).append((b, sp))
        rows.append(dict(panel="a", zeta=z, K=r["cfg"]["model"]["K"], J=r["cfg"]["model"]["J"],
                         replica=r["cfg"]["replica"], t_end=float(r["t"][-1]), bend_end=b, splay_end=sp,
                         growth_rate=np.nan, zeta_c=np.nan, status=r["status"]))
    rates = {}
    for r in res_c:
        m = r["cfg"]["model"]
        g = growth_rate(r)
        rates.setdefault((m["K"], m["J"]), []).append((m["zeta"], g))
        rows.append(dict(panel="b_rate", zeta=m["zeta"], K=m["K"], J=m["J"], replica=r["cfg"]["replica"],
                         t_end=float(r["t"][-1]), bend_end=r["samples"][-1]["b"], splay_end=r["samples"][-1]["s"],
                         growth_rate=g, zeta_c=np.nan, status=r["status"]))
    zc = {kj: zeta_c_of(v) for kj, v in rates.items()}
    for (k, j), v in zc.items():
        rows.append(dict(panel="b_zeta_c", zeta=np.nan, K=k, J=j, replica=-1, t_end=np.nan, bend_end=np.nan,
                         splay_end=np.nan, growth_rate=np.nan, zeta_c=v, status="fit"))
    common.write_csv(out / "fig4_activity_threshold.csv", rows, common.describe(s))

    fig, ax = common.figure(1, 3)
    if not per_zeta:
        ax[0, 0].set_axis_off()
        ax[0, 0].set_title("(a) not run (--panels b)")
    else:
        for sign, ls in ((+1, "-"), (-1, ":")):
            zs = sorted([z for z in per_zeta if np.sign(z) == sign], key=abs)
            for idx, (lab, c) in enumerate((("bend", "C3"), ("splay", "C0"))):
                ms = [common.mean_std([x[idx] for x in per_zeta[z]]) for z in zs]
                ax[0, 0].errorbar(np.abs(zs), [m[0] for m in ms], [m[1] for m in ms], fmt="o" + ls, color=c,
                                  label=f"{lab}, {'extensile' if sign > 0 else 'contractile'}")
        ax[0, 0].set_xscale("log")
        ax[0, 0].set_yscale("log")
        ax[0, 0].set_xlabel("|zeta|")
        ax[0, 0].set_title(f"(a) b, s at the end (t={s['t_run']:g})")
        ax[0, 0].legend(fontsize=7)
    for panel, (var, fixed) in enumerate((("K", J0), ("J", K0)), start=1):
        pts = sorted((kj[0] if var == "K" else kj[1], v) for kj, v in zc.items()
                     if np.isclose(kj[1] if var == "K" else kj[0], fixed))
        if not pts:
            ax[0, panel].set_axis_off()
            ax[0, panel].set_title(f"(b) vs {var}: not run")
            continue
        x = np.array([p[0] for p in pts])
        y = np.array([p[1] for p in pts])
        ax[0, panel].plot(x, y, "ko", label="measured (growth-rate zero)")
        ok = np.isfinite(y) & (y > 0)
        if ok.any():
            i = np.flatnonzero(ok)[ok.sum() // 2]
            xx = np.geomspace(x.min(), x.max(), 20)
            ax[0, panel].plot(xx, y[i] * (xx / x[i]) ** (1 if var == "K" else -1), "k--",
                              label="zeta_c ~ K" if var == "K" else "zeta_c ~ 1/J")
        theory = [zeta_c_linear(v, J0) if var == "K" else zeta_c_linear(K0, v) for v in x]
        ax[0, panel].plot(x, theory, "g:", label="xi K/(3RJ) (l = lambda)")
        ax[0, panel].set_xscale("log")
        ax[0, panel].set_yscale("log")
        ax[0, panel].set_xlabel(var)
        ax[0, panel].set_ylabel("zeta_c")
        ax[0, panel].set_title(f"(b) zeta_c vs {var} ({'J' if var == 'K' else 'K'}={fixed:g})")
        ax[0, panel].legend(fontsize=7)
    common.save(fig, out / "fig4_activity_threshold.png")
    for z in sorted(per_zeta):
        print(f"zeta={z:+g}: (b, s) at end = {per_zeta[z]}")
    for kj in sorted(rates):
        print(f"K={kj[0]:g} J={kj[1]:g}: rates {rates[kj]} -> zeta_c = {zc[kj]:.3g}")
    return out


if __name__ == "__main__":
    main()
