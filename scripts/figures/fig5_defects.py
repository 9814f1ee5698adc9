"""Paper Fig. 5: topological defect statistics.

(a) pair-creation rate and defect density against |zeta| for several gamma (solid extensile,
dotted contractile); (b) mean defect speed / mean v_rms for +1/2 and -1/2; (c) MSD from creation
(/R^2) against time since creation (x R K) at the largest |zeta|; (d) diffusion exponent
against |zeta|; (e) flow and director averaged around +1/2 and -1/2 defects (extensile, largest
|zeta|, gamma = 0.1; every 10 time units). Defects come from Q coarse-grained over ``width`` nodes, sampled every
``sample_every``; tracks link them by the periodic minimum image (max step 6 nodes). Rates and
densities count only the part of each run after its first defect. Rescaled columns: rate x R/K
(per R^2 of area and per 1/(R K) of time), density x R^2. ``rate_over_ceiling`` is the rate over the
most the sampling can show, density / (2 sample_every): near 1, pairs live less than a sample and
the rate is the sampling's, not the model's (at the paper size, sample_every = 10 gave 0.7-0.9 at
|zeta| >= 0.04; 2 gives 0.35 at 0.08). Speeds: ``speed_*_over_vrms`` is a track's path length over its lifetime,
which grows as the sampling gets finer (positions sit on plaquette centres); ``speed_*_lag_over_vrms``, panel (b),
is the mean displacement over SPEED_LAG time units, which does not (docs/results/cpu-2026-12-22-session39).
On a GPU the defects of each sample are found on the device (``warpcell.analysis.defect_finder``): on the host
they took 96 % of a paper-size run.

    PYTHONPATH=. python scripts/figures/fig5_defects.py --size small --out docs/figures
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path

import numpy as np
import warp as wp

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

from warpcell import analysis as wa  # noqa: E402
from warpcell.analysis.defect_finder import DefectFinder  # noqa: E402

OVERRIDES = {
    "tiny": dict(t_run=30.0, sample_every=3.0, zetas=[0.05], gammas=[0.1]),
    # every 0.4: from there to 0.2 the rate and the lagged speeds change by 2-3 % at width 12 and 2.5-5 % at 24; at
    # 2 they are 22-43 % off (docs/results/cpu-2026-12-22-session39)
    "small": dict(t_run=400.0, sample_every=0.4, zetas=[0.02, 0.04], gammas=[0.05, 0.1]),
    "paper": dict(t_run=15000.0, sample_every=0.4, zetas=[0.005, 0.01, 0.02, 0.04, 0.06, 0.08],
                  gammas=[0.01, 0.05, 0.1]),
}
MAX_STEP = 6.0
SPEED_LAG = 2.0  # time units of the lagged speeds: path lengths grow with the sampling, these do not
AVERAGE_EVERY = 10.0  # time units between panel (e)'s window averages, which cost most of a sample


def _averages_due(t, cfg):
    """Panel (e)'s runs average at most every AVERAGE_EVERY: at each sample of 2, a paper-size run takes 830 s."""
    every = max(AVERAGE_EVERY, cfg["sample_every"])
    return bool(cfg.get("average_fields")) and abs(t / every - round(t / every)) < 1e-3


@functools.cache
def _defect_finder(shape, width, device):
    """On a GPU the device finds the defects (29 ms a paper-size frame on the host, most of a run); on the CPU
    numpy's FFTs beat Warp's serial CPU kernels. Both give the same defects (tests/test_defect_finder.py)."""
    if wp.get_device(device).is_cuda:
        return DefectFinder(shape, width, device)
    return functools.partial(wa.defects, width=width)


def sample(sim, fields, cells, cfg):
    Qxx, Qxy, vx, vy = fields["Qxx"], fields["Qxy"], fields["vx"], fields["vy"]
    found = _defect_finder(Qxx.shape, cfg["width"], cfg["device"])(Qxx, Qxy)
    out = dict(x=np.asarray(found.x), y=np.asarray(found.y), charge=np.asarray(found.charge),
               vrms=wa.v_rms(vx, vy))
    if _averages_due(sim.time, cfg):  # panel (e)'s runs only
        hw = min(24, cfg["L"] // 4)
        for q, key in ((0.5, "plus"), (-0.5, "minus")):
            avg = wa.defect_averaged_fields(found, vx, vy, Qxx, Qxy, hw, charge=q)
            if avg.count:
                out[key] = (avg.count, avg.count * avg.vx, avg.count * avg.vy, avg.count * avg.Qxx,
                            avg.count * avg.Qxy)
    return out


class _Frame:
    def __init__(self, smp):
        self.x, self.y, self.charge = smp["x"], smp["y"], smp["charge"]


def analyse(r):
    cfg, m = r["cfg"], r["cfg"]["model"]
    t = np.asarray(r["t"])
    frames = [_Frame(smp) for smp in r["samples"]]
    n = np.array([len(f.x) for f in frames])
    area = cfg["L"] ** 2
    vrms = float(np.mean([smp["vrms"] for smp in r["samples"][1:]])) if len(t) > 1 else np.nan
    res = dict(zeta=m["zeta"], gamma=m["gamma"], replica=cfg["replica"], t_end=float(t[-1]), v_rms=vrms,
               status=r["status"])
    first = np.flatnonzero(n > 0)
    if first.size == 0 or first[0] >= len(t) - 2:
        res.update(t_first=np.nan, rate=np.nan, rate_scaled=np.nan, density=np.nan, density_R2=np.nan,
                   rate_over_ceiling=np.nan, speed_plus_over_vrms=np.nan, speed_minus_over_vrms=np.nan,
                   speed_plus_lag_over_vrms=np.nan, speed_minus_lag_over_vrms=np.nan,
                   alpha_plus=np.nan, alpha_minus=np.nan, n_tracks_plus=0, n_tracks_minus=0)
        return res, {}
    f0 = first[0]
    tracks = wa.track_defects(frames[f0:], (cfg["L"], cfg["L"]), MAX_STEP, times=t[f0:])
    rate = wa.pair_creation_rate(tracks, t[-1] - t[f0], area)
    dens = float(np.mean(wa.defect_density(frames[f0:], area)))
    # the most pair creations a sampling interval can show: every defect new at every sample
    ceiling = dens / (2.0 * float(np.mean(np.diff(t[f0:]))))
    res.update(t_first=float(t[f0]), rate=rate, rate_scaled=rate * m["R"] / m["K"], density=dens,
               density_R2=dens * m["R"] ** 2, rate_over_ceiling=rate / ceiling if ceiling > 0 else np.nan)
    every = float(np.median(np.diff(t[f0:])))
    speed_lag = every * max(1, round(SPEED_LAG / every))  # a whole number of samples
    msd = {}
    for q, key in ((0.5, "plus"), (-0.5, "minus")):
        mine = [tr for tr in tracks if tr.charge == q]
        long = [tr for tr in mine if tr.frames.size >= 3]
        sp = wa.defect_speeds(long)
        res[f"speed_{key}_over_vrms"] = float(np.nanmean(sp)) / vrms if len(long) and vrms > 0 else np.nan
        lagged = wa.defect_speeds(mine, lag=speed_lag)
        res[f"speed_{key}_lag_over_vrms"] = (float(np.nanmean(lagged)) / vrms
                                             if np.any(np.isfinite(lagged)) and vrms > 0 else np.nan)
        lag, d2, cnt = wa.msd_from_creation(mine, created_only=True)
        if lag.size < 4:
            lag, d2, cnt = wa.msd_from_creation(mine, created_only=False)
        good = cnt >= 2
        lag, d2, cnt = lag[good], d2[good], cnt[good]
        msd[key] = (lag, d2, cnt)
        alpha = np.nan
        if lag.size >= 4:
            hi = lag[-1]
            try:
                alpha = wa.diffusion_exponent(lag, d2, lag_range=(max(lag[1], hi / 10), hi))
            except ValueError:  # defects that never moved: no exponent, and the other columns still count
                pass
        res[f"alpha_{key}"] = float(alpha)
        res[f"n_tracks_{key}"] = len(mine)
    return res, msd


def main(argv=None):
    args = common.add_sweep_options(common.parser(__doc__.splitlines()[0])).parse_args(argv)
    s = common.settings(args, OVERRIDES, options=common.SWEEP_OPTIONS)
    out = common.outdir(s)
    print(common.describe(s))
    configs = common.sweep_configs(s)
    zmax, gref = max(s["zetas"]), max(s["gammas"])
    for c in configs:  # panel (e)'s runs; the window averages cost most of a sample, so only they take them
        c["average_fields"] = c["model"]["zeta"] == zmax and c["model"]["gamma"] == gref
    # a kept run with panel (e)'s averages serves a sweep in which it is not panel (e)'s (another --zetas)
    res = common.started(common.run_sweep(configs, sample, s["jobs"], runs_dir=s["runs_dir"], served_by=(
        lambda c: [] if c["average_fields"] else [dict(c, average_fields=True)])))

    rows, msds, summary = [], {}, []
    runs = [{k: r[k] for k in ("cfg", "t", "samples", "status")} for r in res]  # not the final fields: unused here
    for row, msd in common.in_processes(analyse, runs, s["jobs"]):  # the tracking: minutes, serially, at the paper size
        summary.append(row)
        rows.append(dict(panel="run", **row))
        msds[(row["zeta"], row["gamma"], row["replica"])] = msd
    for (z, g, rep), msd in msds.items():
        if abs(z) == zmax and g == gref:
            for key, (lag, d2, cnt) in msd.items():
                for a, b_, c in zip(lag, d2, cnt):
                    rows.append(dict(panel=f"msd_{key}", zeta=z, gamma=g, replica=rep, lag=float(a), msd=float(b_),
                                     count=int(c)))
    # (e) defect-averaged fields, extensile, largest |zeta|, gamma = gref
    avgs = {}
    for r in res:
        if r["cfg"]["average_fields"]:
            for key in ("plus", "minus"):
                for smp in r["samples"]:
                    if key in smp:
                        acc = avgs.setdefault(key, [0, 0, 0, 0, 0])
                        for i in range(5):
                            acc[i] = acc[i] + smp[key][i]
    for key, acc in avgs.items():
        rows.append(dict(panel=f"avg_{key}", zeta=zmax, gamma=gref, count=int(acc[0]),
                         mean_vxi_ahead=float(np.mean((acc[1] / acc[0])[:, acc[1].shape[1] // 2 + 1:]))))
    common.write_csv(out / "fig5_defects.csv", rows, common.describe(s))

    fig, ax = common.figure(2, 4)
    groups = {}
    for row in summary:
        groups.setdefault((row["gamma"], np.sign(row["zeta"])), {}).setdefault(abs(row["zeta"]), []).append(row)

    def curve(a, key, label_fmt):
        for (g, sign), byz in sorted(groups.items()):
            zs = sorted(byz)
            ms = [common.mean_std([rw[key] for rw in byz[z]]) for z in zs]
            a.errorbar(zs, [x[0] for x in ms], [x[1] for x in ms], fmt="o-" if sign > 0 else "s:",
                       label=label_fmt.format(g=g, kind="ext" if sign > 0 else "contr"))

    curve(ax[0, 0], "rate_scaled", "gamma={g:g} {kind}")
    ax[0, 0].set_title("(a) pair-creation rate x R/K")
    curve(ax[1, 0], "density_R2", "gamma={g:g} {kind}")
    ax[1, 0].set_title("(a) defect density x R^2")
    for (g, sign), byz in sorted(groups.items()):
        if g != gref:
            continue
        zs = sorted(byz)
        for key, col in (("speed_plus_lag_over_vrms", "C3"), ("speed_minus_lag_over_vrms", "C0")):
            ms = [common.mean_std([rw[key] for rw in byz[z]]) for z in zs]
            ax[0, 1].errorbar(zs, [x[0] for x in ms], [x[1] for x in ms], fmt="o-" if sign > 0 else "s:", color=col,
                              label=f"{'+' if 'plus' in key else '-'}1/2 {'ext' if sign > 0 else 'contr'}")
        for key, col in (("alpha_plus", "C3"), ("alpha_minus", "C0")):
            ms = [common.mean_std([rw[key] for rw in byz[z]]) for z in zs]
            ax[1, 1].errorbar(zs, [x[0] for x in ms], [x[1] for x in ms], fmt="o-" if sign > 0 else "s:", color=col,
                              label=f"{'+' if 'plus' in key else '-'}1/2 {'ext' if sign > 0 else 'contr'}")
    ax[0, 1].set_title(f"(b) defect speed over {SPEED_LAG:g} / v_rms, gamma={gref:g}")
    ax[1, 1].set_title(f"(d) MSD exponent, gamma={gref:g}")
    ax[1, 1].axhline(1, color="k", lw=0.5)
    RK = 8 * common.BASE_MODEL["K"]
    for col_i, sign in enumerate((+1, -1)):
        a = ax[col_i, 2]
        for (z, g, rep), msd in msds.items():
            if z == sign * zmax and g == gref and rep == 0:
                for key, col in (("plus", "C3"), ("minus", "C0")):
                    if key in msd and msd[key][0].size > 1:
                        lag, d2, _ = msd[key]
                        a.loglog(lag[1:] * RK, d2[1:] / 64, color=col, label=f"{'+' if key == 'plus' else '-'}1/2")
        a.set_title(f"(c) MSD/R^2, zeta={sign * zmax:+g}")
        a.set_xlabel("t x R K")
    for i, key in enumerate(("plus", "minus")):
        a = ax[i, 3]
        if key in avgs:
            acc = avgs[key]
            svals = np.arange(acc[1].shape[0]) - acc[1].shape[0] // 2
            vxm, vym = acc[1] / acc[0], acc[2] / acc[0]
            a.imshow(np.hypot(vxm, vym), origin="lower", extent=[svals[0], svals[-1], svals[0], svals[-1]],
                     cmap="viridis")
            st = max(1, len(svals) // 12)
            a.quiver(svals[::st], svals[::st], vxm[::st, ::st], vym[::st, ::st], color="w")
            a.set_title(f"(e) flow around {'+' if key == 'plus' else '-'}1/2 (n={int(acc[0])})")
        else:
            a.set_title(f"(e) no {'+' if key == 'plus' else '-'}1/2 defects")
    for a in ax[:, :2].ravel():
        a.set_xlabel("|zeta|")
    for a in ax[:, :3].ravel():
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=6)
    common.save(fig, out / "fig5_defects.png")
    common.print_rows(summary)
    return out


if __name__ == "__main__":
    main()
