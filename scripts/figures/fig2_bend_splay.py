"""Paper Fig. 2: bend/splay instabilities from aligned directors.

(a) director field and defects at the end for zeta = +z and -z; (b) total bend b and splay s
(coarse-grained Q, MODEL.md §8) against time for zeta = +z and -z, gamma = 0.05, mean over
replicas; (c) time to the first defect pair against |zeta| (gamma = 0.1 as in the paper),
raw and rescaled by R K. A run of panel (c) stops at the first sample with >= 2 defects; a run
that sees none reports NaN (censored at t_run).

    PYTHONPATH=. python scripts/figures/fig2_bend_splay.py --size small --out docs/figures
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

from warpcell import analysis as wa  # noqa: E402

OVERRIDES = {
    "tiny": dict(t_run=20.0, sample_every=5.0, zeta=0.02, zetas_c=[0.04], onset_t_run=20.0),
    "small": dict(t_run=600.0, sample_every=5.0, zeta=0.01, zetas_c=[0.015, 0.02, 0.03], onset_t_run=600.0),
    "paper": dict(t_run=15000.0, sample_every=10.0, zeta=0.02, zetas_c=[0.005, 0.01, 0.02, 0.04, 0.08],
                  onset_t_run=15000.0),
}


def sample_bs(sim, fields, cells, cfg):
    b, s = wa.bend_splay(fields["Qxx"], fields["Qxy"], cfg["width"])
    n = len(wa.defects(fields["Qxx"], fields["Qxy"], cfg["width"]))
    return dict(b=b, s=s, n_defects=n)


def sample_onset(sim, fields, cells, cfg):
    n = len(wa.defects(fields["Qxx"], fields["Qxy"], cfg["width"]))
    return dict(n_defects=n, stop=n >= 2)


def main(argv=None):
    args = common.parser(__doc__.splitlines()[0]).parse_args(argv)
    s = common.settings(args, OVERRIDES)
    out = common.outdir(s)
    print(common.describe(s))
    z = s["zeta"]
    runs_b = [common.make_config(s, r, zeta=sign * z, gamma=0.05) for sign in (+1, -1) for r in range(s["replicas"])]
    s_c = dict(s, t_run=s["onset_t_run"])
    runs_c = [common.make_config(s_c, r, zeta=sign * a, gamma=0.1)
              for a in s["zetas_c"] for sign in (+1, -1) for r in range(s["replicas"])]
    res = common.run_sweep(runs_b + runs_c, _Sampler(), s["jobs"], runs_dir=s["runs_dir"])
    res_b, res_c = common.started(res[:len(runs_b)]), common.started(res[len(runs_b):])

    rows = []
    for r in res_b:
        m = r["cfg"]["model"]
        for t, smp in zip(r["t"], r["samples"]):
            rows.append(dict(panel="b", zeta=m["zeta"], gamma=m["gamma"], replica=r["cfg"]["replica"], t=float(t),
                             bend=smp["b"], splay=smp["s"], n_defects=smp["n_defects"], t_first_pair=np.nan,
                             t_first_pair_RK=np.nan, status=r["status"]))
    onset = {}
    for r in res_c:
        m = r["cfg"]["model"]
        hit = [t for t, smp in zip(r["t"], r["samples"]) if smp["n_defects"] >= 2]
        t1 = float(hit[0]) if hit else np.nan
        onset.setdefault(m["zeta"], []).append(t1)
        rows.append(dict(panel="c", zeta=m["zeta"], gamma=m["gamma"], replica=r["cfg"]["replica"], t=float(r["t"][-1]),
                         bend=np.nan, splay=np.nan, n_defects=r["samples"][-1]["n_defects"], t_first_pair=t1,
                         t_first_pair_RK=t1 * m["R"] * m["K"], status=r["status"]))
    common.write_csv(out / "fig2_bend_splay.csv", rows, common.describe(s))

    fig, ax = common.figure(2, 3)
    for col, sign in enumerate((+1, -1)):
        mine = [r for r in res_b if np.sign(r["cfg"]["model"]["zeta"]) == sign]
        f = mine[0]["final"]["fields"]
        found = wa.defects(f["Qxx"], f["Qxy"], s["width"])
        wa.plot_nematic(ax[0, col], wa.coarse_grain(f["Qxx"], s["width"]), wa.coarse_grain(f["Qxy"], s["width"]),
                        found, step=max(2, s["L"] // 24))
        ax[0, col].set_title(f"(a) zeta={sign * z:+g}, t={mine[0]['t'][-1]:.0f}")
        n = min(len(r["t"]) for r in mine)
        t = mine[0]["t"][:n]
        for key, lab, ls in (("b", "bend b", "-"), ("s", "splay s", "--")):
            v = np.array([[smp[key] for smp in r["samples"][:n]] for r in mine])
            keep = t > 0
            ax[1, col].semilogy(t[keep], v.mean(0)[keep], ls, label=lab)
        ax[1, col].set_xlabel("t")
        ax[1, col].set_title(f"(b) zeta={sign * z:+g}, gamma=0.05, width {s['width']}")
        ax[1, col].legend()
    for sign, mk in ((+1, "o-"), (-1, "s--")):
        zs = sorted(a for a in onset if np.sign(a) == sign)
        mean = [common.mean_std(onset[a]) for a in zs]
        ax[0, 2].errorbar(np.abs(zs), [m[0] * 8 * 2e-5 for m in mean], [m[1] * 8 * 2e-5 for m in mean], fmt=mk,
                          label="extensile" if sign > 0 else "contractile")
    ax[0, 2].set_yscale("log")
    ax[0, 2].set_xlabel("|zeta|")
    ax[0, 2].set_ylabel("t_first_pair x R K")
    ax[0, 2].set_title("(c) first defect pair, gamma=0.1")
    ax[0, 2].legend()
    ax[1, 2].axis("off")
    ax[1, 2].text(0, 0.5, common.wrapped(s), fontsize=7, va="center")
    common.save(fig, out / "fig2_bend_splay.png")
    for a in sorted(onset):
        print(f"zeta={a:+g}: first pair at t = {onset[a]}")
    for r in res_b:
        smp = r["samples"][-1]
        print(f"zeta={r['cfg']['model']['zeta']:+g} t={r['t'][-1]:.0f}: b={smp['b']:.3g} s={smp['s']:.3g} "
              f"defects={smp['n_defects']}")
    return out


class _Sampler:
    """Picklable dispatch: onset runs (gamma = 0.1) stop at the first pair."""

    def __call__(self, sim, fields, cells, cfg):
        if cfg["model"]["gamma"] == 0.1:
            return sample_onset(sim, fields, cells, cfg)
        return sample_bs(sim, fields, cells, cfg)


if __name__ == "__main__":
    main()
