"""The figure scripts (scripts/figures/) run end to end at --size tiny and write a PNG and a CSV
with the expected columns and finite numbers where the tiny run must have them."""

import importlib.util
import math
import sys
from pathlib import Path

import pytest

FIG_DIR = Path(__file__).resolve().parents[1] / "scripts" / "figures"
sys.path.insert(0, str(FIG_DIR))


def _load(name):
    spec = importlib.util.spec_from_file_location(f"figscript_{name}", FIG_DIR / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _finite(rows, cols):
    for r in rows:
        for c in cols:
            assert r[c] not in ("", None), (c, r)
            assert math.isfinite(float(r[c])), (c, r)


CASES = {
    # script: (csv columns that must exist, columns that must be finite in every row of `where`, where)
    "fig2_bend_splay": (["panel", "zeta", "gamma", "replica", "t", "bend", "splay", "n_defects", "t_first_pair",
                         "t_first_pair_RK", "status"], ["zeta", "t", "bend", "splay", "n_defects"], ("panel", "b")),
    "fig4_activity_threshold": (["panel", "zeta", "K", "J", "replica", "t_end", "bend_end", "splay_end",
                                 "growth_rate", "zeta_c", "status"],
                                ["zeta", "K", "J", "bend_end", "splay_end"], ("panel", "a")),
    "fig5_defects": (["panel", "zeta", "gamma", "replica", "t_end", "v_rms", "rate", "rate_scaled", "density",
                      "density_R2", "rate_over_ceiling", "speed_plus_over_vrms", "speed_minus_over_vrms",
                      "speed_plus_lag_over_vrms", "speed_minus_lag_over_vrms", "alpha_plus", "alpha_minus",
                      "n_tracks_plus", "n_tracks_minus", "status"],
                     ["zeta", "gamma", "t_end", "v_rms"],
                     ("panel", "run")),
    "fig6_flow": (["zeta", "gamma", "replica", "t_end", "v_rms", "v_sum", "vorticity_length", "div_abs",
                   "div_over_vrms_R", "div_coarse_abs", "div_coarse_over_vrms_R", "vortex_count", "status"],
                  ["zeta", "v_rms", "v_sum", "div_abs", "div_over_vrms_R", "div_coarse_abs", "div_coarse_over_vrms_R",
                   "vortex_count"], None),
    "fig7_gaps": (["zeta", "gamma", "mu", "replica", "t_end", "empty_end", "empty_max", "area_mean", "area_std",
                   "status"], ["zeta", "empty_end", "empty_max", "area_mean", "area_std"], None),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_figure_script_tiny(name, tmp_path):
    import common

    mod = _load(name)
    out = mod.main(["--size", "tiny", "--device", "cpu", "--out", str(tmp_path)])
    assert Path(out) == tmp_path
    png, csv_path = tmp_path / f"{name}.png", tmp_path / f"{name}.csv"
    assert png.exists() and png.stat().st_size > 1000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = common.read_csv(csv_path)
    assert rows, "empty CSV"
    cols, finite, where = CASES[name]
    assert set(cols) <= set(rows[0].keys()), set(cols) - set(rows[0].keys())
    sel = [r for r in rows if where is None or r[where[0]] == where[1]]
    assert sel
    _finite(sel, finite)
    assert all(r["status"] == "ok" for r in sel if "status" in r and r["status"] not in ("", "fit"))


def test_sizes_and_j_factor():
    import common

    args = common.parser("x").parse_args(["--size", "paper", "--j-factor", "5"])
    s = common.settings(args)
    assert (s["L"], s["N"], s["t_run"], s["replicas"], s["width"]) == (400, 896, 15000.0, 5, 24)
    cfg = common.make_config(s, 2, zeta=0.01)
    assert cfg["model"]["J"] == pytest.approx(0.02) and cfg["seed"] == 3 and cfg["model"]["mu"] == 10.0
    small = common.settings(common.parser("x").parse_args([]))
    assert small["L"] == 64 and small["N"] == 23 and small["device"] == "cpu"
    # the paper size runs on the paper preset's patch (the automatic 41 loses long runs to stretched cells)
    from warpcell.scene import load_preset

    assert cfg["patch"] == load_preset("paper")["cells"]["patch"] and small["patch"] == 0


def test_a_figure_run_has_the_patch_its_settings_give():
    import common

    args = common.parser("x").parse_args(["--size", "tiny", "--patch", "37", "--t-relax", "1"])
    sim = common.build(common.make_config(common.settings(args), 0, zeta=0.01))
    assert sim.state.patch == 37
    tiny = common.settings(common.parser("x").parse_args(["--size", "tiny", "--t-relax", "1"]))
    auto = common.build(common.make_config(tiny, 0))
    assert auto.state.patch == 41  # 2 ceil(R + 3 lambda) + 1 for R = 8, lambda = 4


def test_lattice_option_keeps_the_size_s_packing():
    import common

    for size, L in (("small", 128), ("paper", 800), ("tiny", 96)):
        base = common.settings(common.parser("x").parse_args(["--size", size]))
        s = common.settings(common.parser("x").parse_args(["--size", size, "--lattice", str(L)]))
        assert s["L"] == L and s["N"] == round(base["N"] * (L / base["L"]) ** 2)
        assert s["N"] / L**2 == pytest.approx(base["N"] / base["L"] ** 2, rel=0.02)
        assert {k: v for k, v in s.items() if k not in ("L", "N")} == {k: v for k, v in base.items()
                                                                        if k not in ("L", "N")}
    with pytest.raises(SystemExit, match="--lattice 20 is below 4R"):
        common.settings(common.parser("x").parse_args(["--lattice", "20"]))


def test_fig4_runs_only_the_panels_and_points_it_is_given(tmp_path, monkeypatch):
    import common

    mod = _load("fig4_activity_threshold")
    seen = []

    def no_runs(configs, sampler, jobs=1, log=print, runs_dir=None):
        """b grows as exp(100 (zeta - 2 zeta_lin) t): the growth-rate zero must come out at 2 x the estimate."""
        seen.extend(configs)
        out = []
        for c in configs:
            m = c["model"]
            sigma = 100.0 * (m["zeta"] - 2.0 * mod.zeta_c_linear(m["K"], m["J"]))
            t = [0.0, 5.0, 10.0, 15.0, 20.0]
            out.append(dict(cfg=c, t=t, samples=[dict(b=math.exp(sigma * x), s=1.0, n_defects=0) for x in t],
                            status="ok"))
        return out

    monkeypatch.setattr(common, "run_sweep", no_runs)
    mod.main(["--size", "tiny", "--lattice", "64", "--panels", "b", "--Ks", "2e-5,4e-4", "--Js", "4e-3",
              "--multiples", "1,3", "--out", str(tmp_path)])
    got = sorted((c["model"]["K"], round(c["model"]["zeta"] / mod.zeta_c_linear(c["model"]["K"], 4e-3), 6))
                 for c in seen)
    assert got == [(2e-5, 1.0), (2e-5, 3.0), (4e-4, 1.0), (4e-4, 3.0)]
    assert all(c["L"] == 64 and c["N"] == round(12 * (64 / 48) ** 2) and c["model"]["J"] == 4e-3 for c in seen)
    fits = {float(r["K"]): float(r["zeta_c"]) for r in common.read_csv(tmp_path / "fig4_activity_threshold.csv")
            if r["panel"] == "b_zeta_c"}
    assert fits == pytest.approx({k: 2.0 * mod.zeta_c_linear(k, 4e-3) for k in (2e-5, 4e-4)}, rel=1e-6)
    seen.clear()
    mod.main(["--size", "tiny", "--panels", "b", "--Ks", "", "--K0", "1e-4", "--Js", "2e-3,8e-3", "--multiples", "1",
              "--out", str(tmp_path)])
    assert sorted((c["model"]["K"], c["model"]["J"]) for c in seen) == [(1e-4, 2e-3), (1e-4, 8e-3)]
    seen.clear()
    mod.main(["--size", "tiny", "--panels", "a", "--out", str(tmp_path)])
    assert seen and all(c["model"]["K"] == 2e-5 and abs(c["model"]["zeta"]) == 0.01 for c in seen)
    with pytest.raises(SystemExit):
        mod.main(["--size", "tiny", "--multiples", "1,two", "--out", str(tmp_path)])


def _time_and_mass(sim, fields, cells, cfg):
    """A sampler at module level, so that the processes of --jobs can unpickle it."""
    return dict(t=float(sim.time), mass=float(sum(float(v.sum()) for v in fields.values())))


def test_sweep_in_processes_matches_the_serial_sweep_and_logs_in_order():
    import common

    s = common.settings(common.parser("x").parse_args(["--size", "tiny", "--t-relax", "1", "--t-run", "2",
                                                         "--sample-every", "1"]))
    configs = [common.make_config(s, r, zeta=z) for z, r in ((0.01, 0), (-0.01, 1), (0.02, 0))]
    lines = []
    serial = common.run_sweep(configs, _time_and_mass, jobs=1, log=lambda m: None)
    parallel = common.run_sweep(configs, _time_and_mass, jobs=2, log=lines.append)
    assert [r["samples"] for r in parallel] == [r["samples"] for r in serial]
    assert [r["cfg"] for r in parallel] == configs
    assert [line.split("]")[0] for line in lines] == ["[1/3", "[2/3", "[3/3"]
    assert len({r["samples"][-1]["mass"] for r in serial}) == 3  # the runs differ, so the order is tested


def test_a_run_whose_relaxation_blows_up_is_logged_and_left_out_and_the_sweep_goes_on():
    import common

    s = common.settings(common.parser("x").parse_args(["--size", "tiny", "--t-relax", "2", "--t-run", "1"]))
    tight = common.settings(common.parser("x").parse_args(["--size", "tiny", "--t-relax", "2", "--t-run", "1",
                                                           "--phi-max", "1.0001"]))
    configs = [common.make_config(tight, 0, zeta=0.01), common.make_config(s, 0, zeta=0.01)]
    lines = []
    res = common.run_sweep(configs, _time_and_mass, jobs=1, log=lines.append)
    assert res[0]["samples"] == [] and res[0]["status"].startswith("failed in the relaxation")
    assert "outside [-0.5, 1.0001]" in res[0]["status"]  # --phi-max reached the simulation's monitor
    assert "t_end=- failed in the relaxation" in lines[0]
    assert res[1]["status"] == "ok" and res[1]["samples"]
    assert common.started(res) == [res[1]]


def test_patch_max_lets_a_run_on_tight_patches_go_on_and_says_so():
    import common

    args = ["--size", "tiny", "--t-relax", "2", "--t-run", "10", "--patch", "21"]
    s, growing = (common.settings(common.parser("x").parse_args(a)) for a in (args, args + ["--patch-max", "41"]))
    assert "patch_max" not in common.make_config(s, 0) and "patch_max=41" in common.describe(growing)
    fixed, grown = common.run_sweep([common.make_config(s, 0, zeta=0.01), common.make_config(growing, 0, zeta=0.01)],
                                    _time_and_mass, jobs=1, log=lambda m: None)
    assert "patch edge" in fixed["status"]
    assert grown["status"].startswith("ok (patches grew from 21: to 29 by t = ") and grown["t"][-1] == 10
    paper = common.settings(common.parser("x").parse_args(["--size", "paper"]))
    assert (paper["patch"], paper["patch_max"]) == (49, 65)  # the preset's: its patches grow
    for bad in (["--size", "paper", "--patch", "81"], ["--size", "tiny", "--patch-max", "65"],
                ["--size", "tiny", "--patch-max", "44"]):
        with pytest.raises(SystemExit, match="--patch-max"):
            common.settings(common.parser("x").parse_args(bad))


def test_zetas_and_gammas_options_set_the_sweep_of_figs_5_to_7():
    import common

    p = common.add_sweep_options(common.parser("x"))
    s = common.settings(p.parse_args(["--size", "tiny", "--zetas", "0.01,0.04", "--gammas", "0.1"]),
                        {"tiny": dict(zetas=[0.02], gammas=[0.05, 0.1])}, options=common.SWEEP_OPTIONS)
    got = [(c["model"]["gamma"], c["model"]["zeta"]) for c in common.sweep_configs(s)]
    assert got == [(0.1, 0.01), (0.1, -0.01), (0.1, 0.04), (0.1, -0.04)]
    with pytest.raises(SystemExit):
        p.parse_args(["--gammas", "0.1,big"])


def test_fig6_box_averaged_divergence_drops_a_flow_of_the_box_s_period_and_keeps_the_tissue_scale():
    """A divergence at the period of the box (``width`` nodes) averages to 0; one at the lattice's scale keeps the
    box's factor sin(w k / 2) / (w tan(k / 2)) (an even box: half weights on its two end nodes)."""
    import numpy as np

    mod = _load("fig6_flow")
    L, width = 96, 12
    x = np.tile(np.arange(L), (L, 1))
    cfg = {"width": width, "model": {"R": 8.0}}
    for period, kept in ((width, 0.0), (L, np.sin(np.pi * width / L) / (width * np.tan(np.pi / L)))):
        k = 2 * np.pi / period  # vy: a shear, for a vorticity that is not 0; it has no divergence
        fields = {"vx": np.sin(k * x), "vy": np.cos(k * x)}
        out = mod.sample(None, fields, None, cfg)
        assert out["div"] > 0.1 * k
        np.testing.assert_allclose(out["div_coarse"], kept * out["div"], atol=1e-12)


def test_fig5_averages_fields_around_defects_only_in_panel_e_s_runs(monkeypatch, tmp_path):
    import numpy as np

    import common

    mod = _load("fig5_defects")
    seen = []

    class Captured(Exception):
        pass

    def capture(configs, sampler, jobs=1, log=print, runs_dir=None, served_by=None):
        seen.extend(configs)
        raise Captured

    monkeypatch.setattr(common, "run_sweep", capture)
    with pytest.raises(Captured):
        mod.main(["--size", "tiny", "--zetas", "0.01,0.04", "--gammas", "0.05,0.1", "--out", str(tmp_path)])
    marked = {(c["model"]["zeta"], c["model"]["gamma"]) for c in seen if c["average_fields"]}
    assert marked == {(0.04, 0.1)} and len(seen) == 8
    y, x = np.mgrid[0:48, 0:48].astype(float)
    theta = 0.5 * np.arctan2(y - 23.5, x - 11.5) - 0.5 * np.arctan2(y - 23.5, x - 35.5)  # a +½ and a -½
    fields = dict(Qxx=np.cos(2 * theta), Qxy=np.sin(2 * theta), vx=np.ones((48, 48)), vy=np.zeros((48, 48)))
    cfg = dict(width=1, L=48, sample_every=2.0, device="cpu")

    class At:
        def __init__(self, time):
            self.time = time

    plain = mod.sample(At(20.0), fields, None, dict(cfg, average_fields=False))
    full = mod.sample(At(20.0), fields, None, dict(cfg, average_fields=True))
    between = mod.sample(At(22.0), fields, None, dict(cfg, average_fields=True))  # averages every 10 units only
    assert sorted(plain["charge"]) == [-0.5, 0.5] and "plus" not in plain and "minus" not in plain
    assert full["plus"][0] == 1 and full["minus"][0] == 1 and "plus" not in between
    for k in ("x", "y", "charge"):
        assert np.array_equal(plain[k], full[k]) and np.array_equal(plain[k], between[k])


def test_a_sweep_with_a_runs_dir_reads_back_what_it_kept_and_runs_only_the_rest(tmp_path, monkeypatch):
    import common

    s = common.settings(common.parser("x").parse_args(["--size", "tiny", "--t-relax", "1", "--t-run", "2",
                                                         "--sample-every", "1"]))
    configs = [common.make_config(s, r, zeta=z) for z, r in ((0.01, 0), (-0.01, 1))]
    first = common.run_sweep(configs, _time_and_mass, log=lambda m: None, runs_dir=tmp_path / "runs")
    assert sorted(f.suffix for f in (tmp_path / "runs").iterdir()) == [".pkl", ".pkl"]  # nothing half-written left
    ran = []
    real = common.run_one
    monkeypatch.setattr(common, "run_one", lambda job: ran.append(job[0]) or real(job))
    lines = []
    more = configs + [common.make_config(s, 0, zeta=0.02)]
    again = common.run_sweep(more, _time_and_mass, log=lines.append, runs_dir=tmp_path / "runs")
    assert ran == [more[2]]  # only the new configuration ran
    assert [r["samples"] for r in again[:2]] == [r["samples"] for r in first]
    assert [("kept in" in line) for line in lines] == [True, True, False]
    assert [line.split("]")[0] for line in lines] == ["[1/3", "[2/3", "[3/3"]
    other = common.run_sweep(configs[:1], _other_sampler, log=lambda m: None, runs_dir=tmp_path / "runs")
    assert "other" in other[0]["samples"][0]  # another sampler is another run, not the kept one
    kept = sorted((tmp_path / "runs").glob("*.pkl"), key=lambda p: p.stat().st_mtime)[0]
    kept.write_bytes(b"not a pickle")
    ran.clear()
    lines.clear()
    common.run_sweep(more, _time_and_mass, log=lines.append, runs_dir=tmp_path / "runs")
    assert len(ran) == 1 and any("is unreadable" in line for line in lines)  # a spoilt file is run again


def test_a_kept_run_serves_a_configuration_it_was_declared_to_serve(tmp_path, monkeypatch):
    """Fig. 5's case: a run kept with panel (e)'s averages serves the same run asked for without them."""
    import common

    s = common.settings(common.parser("x").parse_args(["--size", "tiny", "--t-relax", "1", "--t-run", "2",
                                                         "--sample-every", "1"]))
    with_extra = dict(common.make_config(s, 0, zeta=0.01), average_fields=True)
    plain = dict(with_extra, average_fields=False)
    first = common.run_sweep([with_extra], _time_and_mass, log=lambda m: None, runs_dir=tmp_path)
    ran = []
    real = common.run_one
    monkeypatch.setattr(common, "run_one", lambda job: ran.append(job[0]) or real(job))

    def served_by(c):
        return [] if c["average_fields"] else [dict(c, average_fields=True)]

    again = common.run_sweep([plain], _time_and_mass, log=lambda m: None, runs_dir=tmp_path, served_by=served_by)
    assert ran == [] and again[0]["samples"] == first[0]["samples"]
    assert again[0]["cfg"] == plain  # under the configuration asked for, not the kept one's
    common.run_sweep([plain], _time_and_mass, log=lambda m: None, runs_dir=tmp_path)
    assert ran == [plain]  # without served_by, only its own key counts
    ran.clear()
    common.run_sweep([with_extra], _time_and_mass, log=lambda m: None, runs_dir=tmp_path, served_by=served_by)
    assert ran == []  # its own, kept at first
    (tmp_path / f"{common._run_key(with_extra, _time_and_mass)}.pkl").unlink()
    common.run_sweep([with_extra], _time_and_mass, log=lambda m: None, runs_dir=tmp_path, served_by=served_by)
    assert ran == [with_extra]  # the plain run kept beside it does not serve a request for more


def _other_sampler(sim, fields, cells, cfg):
    return dict(other=float(sim.time))


def test_fig5_rate_over_ceiling_is_one_when_every_pair_lives_one_sample_and_zero_when_none_is_made():
    import numpy as np

    mod = _load("fig5_defects")
    rng = np.random.default_rng(3)
    L, n, every = 200, 20, 2.0
    t = every * np.arange(60)

    def run(fresh):
        xy = rng.uniform(0, L, (n, 2))
        samples = []
        for _ in t:
            if fresh:  # all defects replaced by ones far from every old one: each lives one sample
                xy = (xy + L / 2 + rng.uniform(-1, 1, (n, 2))) % L
            samples.append(dict(x=xy[:, 0].copy(), y=xy[:, 1].copy(), charge=np.repeat([0.5, -0.5], n // 2),
                                vrms=1.0))
        cfg = dict(L=L, replica=0, model=dict(zeta=0.1, gamma=0.1, R=8.0, K=2e-5))
        return mod.analyse(dict(cfg=cfg, t=t, samples=samples, status="ok"))[0]

    fresh, still = run(True), run(False)
    # 59 of the 60 samples bring n new defects, n/2 pairs; the ceiling counts all 60
    assert abs(fresh["rate_over_ceiling"] - 1.0) < 0.03, fresh["rate_over_ceiling"]
    assert still["rate_over_ceiling"] == 0.0 and still["rate"] == 0.0
    assert math.isnan(still["alpha_plus"])  # defects that never move have no exponent, and the row is still made


def test_dt_option_reaches_the_run_and_must_divide_the_sampling_interval():
    import common

    args = common.parser("x").parse_args(["--size", "tiny", "--dt", "0.1", "--t-relax", "1"])
    s = common.settings(args)
    sim = common.build(common.make_config(s, 0, zeta=0.01))
    assert sim.numerics.dt == pytest.approx(0.1) and "dt=0.1 heun" in common.describe(s)
    default = common.settings(common.parser("x").parse_args(["--size", "tiny"]))
    assert default["dt"] == 0.2
    for bad in ("0.15", "0", "-0.1"):  # tiny samples every 5: 0.15 leaves a part step
        with pytest.raises(SystemExit, match=f"--dt {float(bad):g} must be positive and divide"):
            common.settings(common.parser("x").parse_args(["--size", "tiny", "--dt", bad]))
