"""Paper Fig. 6: global flow of the active turbulence.

(a) v_rms and <vx + vy> against zeta for several gamma; (b) vorticity length (first minimum of
the radially averaged vorticity autocorrelation) against zeta; (c) distribution of vortex areas
(connected Okubo-Weiss W < 0 regions, / pi R^2) for several zeta at the largest gamma; (d) mean
|div v| / (v_rms / R) against zeta. All from the raw tissue velocity v = sum_i v_i phi_i,
averaged over the samples with t >= t_run / 3 (the paper averages its whole run), then over
replicas. Panel (d) also shows (dashed) the divergence of v box-averaged over ``width`` first, as
the analysis behind the paper treats its fields (MODEL.md section 8), over the same v_rms: at the
paper's width 24 it is the measure whose gamma order is the paper's (docs/FIGURES.md).

    PYTHONPATH=. python scripts/figures/fig6_flow.py --size small --out docs/figures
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
    "small": dict(t_run=300.0, sample_every=10.0, zetas=[0.01, 0.02, 0.04], gammas=[0.05, 0.1]),
    "paper": dict(t_run=15000.0, sample_every=50.0, zetas=[0.0003, 0.001, 0.003, 0.01, 0.02, 0.04, 0.06, 0.08],
                  gammas=[0.01, 0.05, 0.1]),
}
BINS = np.linspace(0, 3, 31)  # vortex area / pi R^2


def sample(sim, fields, cells, cfg):
    vx, vy = fields["vx"], fields["vy"]
    R = cfg["model"]["R"]
    areas = wa.vortex_areas(wa.okubo_weiss(vx, vy)) / (np.pi * R * R)
    hist, _ = np.histogram(np.clip(areas, 0, BINS[-1] - 1e-9), bins=BINS)
    coarse = [wa.coarse_grain(c, cfg["width"]) for c in (vx, vy)]
    return dict(v_rms=wa.v_rms(vx, vy), v_sum=float(np.mean(vx + vy)),
                l_omega=wa.vorticity_length(*wa.vorticity_correlation(vx, vy)),
                div=float(np.mean(np.abs(wa.divergence(vx, vy)))),
                div_coarse=float(np.mean(np.abs(wa.divergence(*coarse)))), vortex_hist=hist)


def main(argv=None):
    args = common.add_sweep_options(common.parser(__doc__.splitlines()[0])).parse_args(argv)
    s = common.settings(args, OVERRIDES, options=common.SWEEP_OPTIONS)
    out = common.outdir(s)
    print(common.describe(s))
    configs = common.sweep_configs(s)
    res = common.started(common.run_sweep(configs, sample, s["jobs"], runs_dir=s["runs_dir"]))

    rows, hists = [], {}
    for r in res:
        m, t = r["cfg"]["model"], np.asarray(r["t"])
        use = [smp for tt, smp in zip(t, r["samples"]) if tt >= r["cfg"]["t_run"] / 3 and tt > 0]
        if not use:
            use = r["samples"][-1:]
        vr = float(np.mean([u["v_rms"] for u in use]))
        row = dict(zeta=m["zeta"], gamma=m["gamma"], replica=r["cfg"]["replica"], t_end=float(t[-1]), v_rms=vr,
                   v_sum=float(np.mean([u["v_sum"] for u in use])),
                   vorticity_length=float(np.nanmean([u["l_omega"] for u in use]))
                   if np.isfinite([u["l_omega"] for u in use]).any() else np.nan,
                   div_abs=float(np.mean([u["div"] for u in use])),
                   div_coarse_abs=float(np.mean([u["div_coarse"] for u in use])))
        for key in ("div", "div_coarse"):
            row[f"{key}_over_vrms_R"] = row[f"{key}_abs"] / (vr / m["R"]) if vr > 0 else np.nan
        row["vortex_count"] = int(sum(u["vortex_hist"].sum() for u in use))
        row["status"] = r["status"]
        rows.append(row)
        h = hists.setdefault((m["zeta"], m["gamma"]), np.zeros(len(BINS) - 1))
        h += sum(u["vortex_hist"] for u in use)
    common.write_csv(out / "fig6_flow.csv", rows, common.describe(s)
                     + "\nvortex-area histograms (bins of A/piR^2 = " + ", ".join(f"{b:g}" for b in BINS) + "):\n"
                     + "\n".join(f"zeta={k[0]:g} gamma={k[1]:g}: " + " ".join(str(int(x)) for x in h)
                                 for k, h in sorted(hists.items())))

    fig, ax = common.figure(1, 4)
    groups = {}
    for row in rows:
        groups.setdefault((row["gamma"], np.sign(row["zeta"])), {}).setdefault(abs(row["zeta"]), []).append(row)
    for (g, sign), byz in sorted(groups.items()):
        zs = sorted(byz)
        lab = f"gamma={g:g} {'ext' if sign > 0 else 'contr'}"
        for a, key, fmt in ((ax[0, 0], "v_rms", "o-" if sign > 0 else "s:"), (ax[0, 1], "vorticity_length", None),
                            (ax[0, 3], "div_over_vrms_R", None)):
            ms = [common.mean_std([rw[key] for rw in byz[z]]) for z in zs]
            a.errorbar(zs, [x[0] for x in ms], [x[1] for x in ms], fmt=fmt or ("o-" if sign > 0 else "s:"), label=lab)
        for a, key, name in ((ax[0, 0], "v_sum", "<vx+vy>"), (ax[0, 3], "div_coarse_over_vrms_R", "box-averaged")):
            ms = [common.mean_std([rw[key] for rw in byz[z]]) for z in zs]
            a.plot(zs, [x[0] for x in ms], "--", label=f"{name} {lab}")
    ax[0, 0].set_title("(a) v_rms (markers), <vx+vy> (dashed)")
    ax[0, 1].set_title("(b) vorticity length")
    ax[0, 3].set_title(f"(d) <|div v|> / (v_rms/R); dashed: v over {s['width']} nodes")
    gref = max(s["gammas"])
    centres = 0.5 * (BINS[1:] + BINS[:-1])
    for (z, g), h in sorted(hists.items()):
        if g == gref and h.sum() > 0:
            ax[0, 2].semilogy(centres, np.where(h > 0, h / h.sum() / np.diff(BINS), np.nan), "o-", ms=3,
                              label=f"zeta={z:+g}")
    ax[0, 2].set_title(f"(c) vortex areas, gamma={gref:g}")
    ax[0, 2].set_xlabel("A / pi R^2")
    ax[0, 2].set_ylabel("pdf")
    for a in (ax[0, 0], ax[0, 1], ax[0, 3]):
        a.set_xlabel("|zeta|")
    for a in ax.ravel():
        a.legend(fontsize=6)
    common.save(fig, out / "fig6_flow.png")
    common.print_rows(rows)
    return out


if __name__ == "__main__":
    main()
