"""Paper Fig. 7: activity-induced gaps.

(a) Sigma phi at the end of the run with the cell contours phi_i = 1/2, for the smallest and the
largest extensile zeta; (b) empty fraction (Sigma phi < 0.2) against time, and its value at the
end (mean of the last fifth of the samples) against zeta, for each gamma; (c) distributions of
the cell areas A_i = int phi_i^2 (the area of the model's constraint, as in the code behind the
paper), / pi R^2, pooled over the second half of the run; dashed: hexagon 3 sqrt(3) R^2 / 2,
dotted: circle pi R^2.

Default mu = 3 here (the presets' value; with mu = 10 no gap opened on the small lattice): a
run in which a cell dissolves stops there and its CSV row says so (``status``).

    PYTHONPATH=. python scripts/figures/fig7_gaps.py --size small --out docs/figures
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

from warpcell import analysis as wa  # noqa: E402

OVERRIDES = {
    "tiny": dict(t_run=20.0, sample_every=5.0, zetas=[0.02], gammas=[0.05]),
    "small": dict(t_run=300.0, sample_every=10.0, zetas=[0.005, 0.01, 0.02], gammas=[0.05]),
    "paper": dict(t_run=15000.0, sample_every=50.0, zetas=[0.005, 0.01, 0.02, 0.04, 0.06, 0.08],
                  gammas=[0.01, 0.05, 0.1]),
}


def sample(sim, fields, cells, cfg):
    return dict(empty=wa.empty_fraction(fields["phi_sum"]), areas=np.asarray(cells["area"], np.float32))


def main(argv=None):
    p = common.add_sweep_options(common.parser(__doc__.splitlines()[0]))
    p.set_defaults(mu=3.0)
    args = p.parse_args(argv)
    s = common.settings(args, OVERRIDES, options=common.SWEEP_OPTIONS)
    out = common.outdir(s)
    print(common.describe(s))
    zmin, zmax = min(s["zetas"]), max(s["zetas"])
    configs = common.sweep_configs(s)
    for c in configs:  # keep the cells of the first replica at the extreme extensile activities (the zetas are > 0)
        m = c["model"]
        c["keep_cells"] = (c["replica"] == 0 and m["zeta"] in (zmin, zmax) and m["gamma"] == s["gammas"][0]
                           and s["N"] * s["L"] ** 2 <= 2e7)
    res = common.started(common.run_sweep(configs, sample, s["jobs"], runs_dir=s["runs_dir"]))

    rows, series, areas = [], {}, {}
    R = common.BASE_MODEL["R"]
    for r in res:
        m, t = r["cfg"]["model"], np.asarray(r["t"])
        e = np.array([smp["empty"] for smp in r["samples"]])
        n = len(e)
        end = float(np.mean(e[n - max(1, n // 5):]))
        half = [smp["areas"] for tt, smp in zip(t, r["samples"]) if tt >= t[-1] / 2]
        a = np.concatenate(half) / (np.pi * R * R)
        areas.setdefault((m["zeta"], m["gamma"]), []).append(a)
        series.setdefault((m["zeta"], m["gamma"]), []).append((t, e))
        rows.append(dict(zeta=m["zeta"], gamma=m["gamma"], mu=m["mu"], replica=r["cfg"]["replica"],
                         t_end=float(t[-1]), empty_end=end, empty_max=float(e.max()),
                         area_mean=float(a.mean()), area_std=float(a.std()), status=r["status"]))
    common.write_csv(out / "fig7_gaps.csv", rows, common.describe(s))

    fig, ax = common.figure(1, 5)
    snaps = [r for r in res if r["cfg"].get("keep_cells")]
    if not snaps:  # paper size: no per-cell fields kept; show Sigma phi alone
        snaps = [r for r in res if r["cfg"]["replica"] == 0 and r["cfg"]["model"]["zeta"] in (zmin, zmax)][:2]
    for i, r in enumerate(snaps[:2]):
        f = r["final"]
        wa.plot_phi(ax[0, i], f["fields"]["phi_sum"], f.get("cell_fields"))
        m = r["cfg"]["model"]
        ax[0, i].set_title(f"(a) zeta={m['zeta']:+g} gamma={m['gamma']:g} t={r['t'][-1]:.0f}", fontsize=8)
    for (z, g), lst in sorted(series.items()):
        t, e = lst[0]
        ax[0, 2].plot(t, e, "-" if z > 0 else ":", label=f"zeta={z:+g} g={g:g}")
    ax[0, 2].set_title("(b) empty fraction vs t (replica 0)")
    ax[0, 2].set_xlabel("t")
    groups = {}
    for row in rows:
        groups.setdefault((row["gamma"], np.sign(row["zeta"])), {}).setdefault(abs(row["zeta"]), []).append(row)
    for (g, sign), byz in sorted(groups.items()):
        zs = sorted(byz)
        ms = [common.mean_std([rw["empty_end"] for rw in byz[z]]) for z in zs]
        ax[0, 3].errorbar(zs, [x[0] for x in ms], [x[1] for x in ms], fmt="o-" if sign > 0 else "s:",
                          label=f"gamma={g:g} {'ext' if sign > 0 else 'contr'}")
    ax[0, 3].set_title("(b) empty fraction at the end")
    ax[0, 3].set_xlabel("|zeta|")
    for (z, g), lst in sorted(areas.items()):
        a = np.concatenate(lst)
        c, d = wa.cell_area_distribution(a, 1 / np.sqrt(np.pi), bins=25, range=(0, 1.5))
        ax[0, 4].plot(c, d, "-" if z > 0 else ":", label=f"zeta={z:+g} g={g:g}")
    ax[0, 4].axvline(3 * np.sqrt(3) / 2 / np.pi, color="k", ls="--", lw=0.8)
    ax[0, 4].axvline(1.0, color="k", ls=":", lw=0.8)
    ax[0, 4].set_xlabel("A_i / pi R^2  (A_i = int phi_i^2)")
    ax[0, 4].set_title("(c) cell areas")
    for a in ax[0, 2:]:
        a.legend(fontsize=6)
    common.save(fig, out / "fig7_gaps.png")
    common.print_rows(rows, skip=())  # a dissolved run says so
    return out


if __name__ == "__main__":
    main()
