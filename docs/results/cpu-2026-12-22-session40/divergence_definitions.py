"""Session 40's CPU probe of Fig. 6(d)'s γ order: which measure of ⟨|∇·v|⟩ rises with γ, as the paper's panel does?

fig6_flow.py takes the divergence of the raw tissue velocity v = Σ φ_i v_i, and at the paper's size it falls as γ
rises (docs/FIGURES.md, *Fig. 6 at γ = 0.01*). This samples, from the same frames, the raw measure and three others a
reader of the paper might have meant: v box-averaged over `--width` and over 24 nodes first (the analysis behind the
paper coarse-grains its fields, MODEL.md §8); the raw v on the tissue only (Σφ ≥ 0.2, gaps left out); and the
velocity per unit of cell, u = v / Σφ, on the tissue. Each is averaged over t ≥ t_run / 3 and divided by v_rms / R
(the raw v_rms, as panel (d)); the coarse ones also by their own v_rms / R.

    PYTHONPATH=. python docs/results/cpu-2026-12-22-session40/divergence_definitions.py --size small --lattice 128 \
        --gammas 0.01,0.05,0.1 --zetas 0.04,0.08 --patch 53 --phi-max 2.5 --t-run 1000 --replicas 1 --jobs 2 \
        --out docs/results/cpu-2026-12-22-session40/divergence
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "scripts" / "figures"))
import common  # noqa: E402

from warpcell import analysis as wa  # noqa: E402

TISSUE = 0.2  # Σφ at and above which a node is tissue (the gap threshold, MODEL.md §8)


class Sampler:
    """The divergence measures of one frame; a class so that the coarse widths travel to spawned processes."""

    def __init__(self, widths):
        self.widths = tuple(widths)

    def __call__(self, sim, fields, cells, cfg):
        vx, vy, s = fields["vx"], fields["vy"], fields["phi_sum"]
        tissue = s >= TISSUE
        inner = tissue.copy()  # tissue nodes whose four neighbours are tissue: u's central differences are defined
        for shift, axis in ((1, 0), (-1, 0), (1, 1), (-1, 1)):
            inner &= np.roll(tissue, shift, axis)
        ux, uy = (np.where(tissue, c / np.where(tissue, s, 1.0), 0.0) for c in (vx, vy))
        div = np.abs(wa.divergence(vx, vy))
        out = dict(v_rms=wa.v_rms(vx, vy), empty=float(np.mean(~tissue)), div_raw=float(np.mean(div)),
                   div_tissue=float(np.mean(div[tissue])) if tissue.any() else np.nan,
                   div_u=float(np.mean(np.abs(wa.divergence(ux, uy))[inner])) if inner.any() else np.nan)
        for w in self.widths:
            cx, cy = wa.coarse_grain(vx, w), wa.coarse_grain(vy, w)
            out[f"v_rms_w{w}"] = wa.v_rms(cx, cy)
            out[f"div_w{w}"] = float(np.mean(np.abs(wa.divergence(cx, cy))))
        return out


def main(argv=None):
    args = common.add_sweep_options(common.parser(__doc__.splitlines()[0])).parse_args(argv)
    s = common.settings(args, options=common.SWEEP_OPTIONS)
    out = common.outdir(s)
    print(common.describe(s))
    sampler = Sampler(sorted({s["width"], 24}))
    res = common.started(common.run_sweep(common.sweep_configs(s), sampler, s["jobs"], runs_dir=s["runs_dir"]))
    rows = []
    for r in res:
        m, t = r["cfg"]["model"], np.asarray(r["t"])
        use = [x for tt, x in zip(t, r["samples"]) if tt >= r["cfg"]["t_run"] / 3 and tt > 0] or r["samples"][-1:]
        mean = {k: float(np.mean([u[k] for u in use])) for k in use[0]}
        scale = mean["v_rms"] / m["R"]
        row = dict(zeta=m["zeta"], gamma=m["gamma"], t_end=float(t[-1]), v_rms=mean["v_rms"], empty=mean["empty"])
        for k in ("div_raw", "div_tissue", "div_u") + tuple(f"div_w{w}" for w in sampler.widths):
            row[k] = mean[k] / scale
        for w in sampler.widths:
            row[f"div_w{w}_own"] = mean[f"div_w{w}"] / (mean[f"v_rms_w{w}"] / m["R"])
        row["status"] = r["status"]
        rows.append(row)
    common.write_csv(out / "divergence.csv", rows, common.describe(s)
                     + "\neach div column is <|div|> / (v_rms / R), v_rms the raw one; *_own: by that field's v_rms")
    common.print_rows(rows)


if __name__ == "__main__":
    main()
