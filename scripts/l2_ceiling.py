"""The L2 ceiling of a step: Nsight Compute's counters for each kernel of one Heun step (``profile_step.py``), and
the steps/s the step would reach if every kernel ran at the peak throughput of the L2 (or of DRAM), beside the copy
roofline that ``bench.py`` reports against.

The kernels' data flow moves each lattice field through the L2 once per patch node (a site lies under 11-13 patches
at P = 45-49), which the roofline's floor counts once per site. So the L2, not DRAM, may bound them: this prints how
far.

    python scripts/l2_ceiling.py --cells 14336 --csv ncu_14336.csv             # on the GPU machine: runs ncu
    python scripts/l2_ceiling.py --from-csv ncu_14336.csv --cells 14336 --copy-GBps 3003    # a saved run, anywhere
    python scripts/l2_ceiling.py --from-log docs/results/h100-2026-12-14-session12/call1/ncu_curve.log \
        --cells 14336 --patch 45 --copy-GBps 3004        # ncu's text log with the SpeedOfLight section
    python scripts/l2_ceiling.py --from-log docs/results/h100-2026-12-14-session12/call1/ncu_curve.log \
        --fit-with docs/results/h100-2026-12-14-session12/call1/ncu_seeded.log --lattice-accesses 0.49 \
        --cells 14336 --patch 45 --copy-GBps 3004        # the L2's work fitted, and option (d)'s step
    (add --fuse-forces: the step of a J = 0 scene whose force sum runs inside its rate kernel; --rate-sums-bytes 8
    or 4: the step if the rate kernels pulled that many bytes of the sums a node, docs/results/session29's layouts)

Each kernel's row also has the bytes it requests from the L2 by a model (``requested_bytes``) and the rate they imply
at its L2 throughput. Across blocks served in curve order and as seeded (session 12) that rate differs (5.6 and 3.6
TB/s): the L2 also works through its misses' DRAM traffic, which ``--fit-with`` fits as a second term.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

# the counters read (Hopper names); CORE is what the ceiling needs, in case this ncu lacks one of the others
CORE = ["gpu__time_duration.sum", "lts__throughput.avg.pct_of_peak_sustained_elapsed",
        "dram__throughput.avg.pct_of_peak_sustained_elapsed", "dram__bytes_read.sum", "dram__bytes_write.sum",
        "lts__t_sectors.sum"]
EXTRA = ["lts__t_sectors_op_read.sum", "lts__t_sectors_op_write.sum", "lts__t_sectors_op_red.sum",
         "lts__t_sectors_op_atom.sum", "lts__t_sector_hit_rate.pct", "l1tex__throughput.avg.pct_of_peak_sustained_elapsed",
         "sm__throughput.avg.pct_of_peak_sustained_elapsed", "smsp__inst_executed.sum"]
# ncu's units in base units: the CSV's (``--print-units base``) and the text log's abbreviations
UNITS = {"": 1.0, "%": 1.0, "byte": 1.0, "Kbyte": 1e3, "Mbyte": 1e6, "Gbyte": 1e9, "sector": 1.0, "Ksector": 1e3,
         "Msector": 1e6, "Gsector": 1e9, "inst": 1.0, "Kinst": 1e3, "Minst": 1e6, "Ginst": 1e9, "second": 1.0,
         "nsecond": 1e-9, "usecond": 1e-6, "msecond": 1e-3, "ns": 1e-9, "us": 1e-6, "ms": 1e-3, "Gbyte/s": 1e9,
         "Tbyte/s": 1e12}
SECTOR = 32  # bytes
# ncu's text log (``--section SpeedOfLight``, and MemoryWorkloadAnalysis for the DRAM bytes): a launch's header, its
# rows, and the counters they are
LAUNCH = re.compile(r"^\s+(\S+) \(\d+, \d+, \d+\)x\(\d+, \d+, \d+\), Context")
ROW = re.compile(r"^\s+(\S.*?)\s{2,}(\S+)\s+([\d,.]+)$")
SECTION_ROWS = {"Duration": "gpu__time_duration.sum", "L2 Cache Throughput": "lts__throughput.avg.pct_of_peak_sustained_elapsed",
                "DRAM Throughput": "dram__throughput.avg.pct_of_peak_sustained_elapsed",
                "L2 Hit Rate": "lts__t_sector_hit_rate.pct", "Memory Throughput": "dram_bytes_per_s"}


def requested_bytes(cells: int, P: int, L: int, lattice_accesses: float = 1.0, fused: bool = False,
                    rate_sums: int = 16) -> list[float]:
    """A model of the bytes each kernel of a Heun step (forces, predictor, forces, corrector) requests from the L2,
    float32, J != 0. Per patch node: a forces kernel reads phi and gathers the float4 sums, then reduces the float2
    velocity; a rate kernel walks the patch buffers its ``bench.patch_passes`` say (less the forces' read of its
    input) and reads back the new state it wrote to sum it, gathers the sums and the velocity and reduces the next
    state's sums. Per site, each rate kernel zeroes one set of lattice fields. ``lattice_accesses``: how often a
    node's site is gathered and reduced (1 here; less if a block served several cells: ``cell_locality.py``).
    ``fused``: a scene with J = 0, where no omega needs every cell's force before a rate, so one kernel an
    evaluation (predictor, corrector) sums its cell's force and then walks its patch again for the rate: the same
    phi bytes, the sums gathered once and no velocity. ``rate_sums``: the sector bytes a rate kernel pulls for the one
    sum (sum phi^2) it reads, 16 from one 4-vector a site (the engine), 8 from planes of pairs, 4 from scalar planes
    (``docs/results/session29``)."""
    import bench
    from warpcell.stepper import step_updates

    nodes, sites = cells * P * P, L * L
    forces = nodes * (4 + (16 + 8) * lattice_accesses)
    out = []
    for update in step_updates("heun", 0):
        phi = 4 * (bench.patch_passes(update) - 1 + update.fills)
        clear = (16 + 4 + 8) * sites * update.fills
        if fused:
            out.append(nodes * (4 + phi + (16 + 16) * lattice_accesses) + clear)
        else:
            out += [forces, nodes * (phi + (rate_sums + 8 + 16) * lattice_accesses) + clear]
    return out


def busy_s(k: dict) -> float:
    """A kernel's time at the L2's peak: its time x its L2 throughput in % of peak."""
    return k["gpu__time_duration.sum"] * k["lts__throughput.avg.pct_of_peak_sustained_elapsed"] / 100


def fit_l2_work(runs: list[tuple[list[dict], list[float]]]) -> tuple[float, float, float]:
    """Fit busy_s = requested / A + DRAM bytes / B over the kernels of several profiled runs of one scene, each given
    as (kernels, their ``requested_bytes``): the L2 works through the bytes the kernels request and, besides, the
    DRAM traffic of its misses. Returns A and B (bytes/s) and the largest residual, relative to busy_s."""
    import numpy as np

    rows = [(b, k["dram_bytes"], busy_s(k)) for kernels, model in runs for k, b in zip(kernels, model)]
    x = np.array([r[:2] for r in rows])
    y = np.array([r[2] for r in rows])
    (inv_a, inv_b), *_ = np.linalg.lstsq(x, y, rcond=None)
    return 1 / inv_a, 1 / inv_b, float(np.max(np.abs(x @ [inv_a, inv_b] - y) / y))


def run_ncu(cells: int, csv_path: Path, metrics: list[str]) -> int:
    """Nsight Compute on one step of ``cells`` cells; its CSV (one row per kernel and counter) into ``csv_path``."""
    cmd = ["ncu", "--profile-from-start", "off", "--clock-control", "none", "--csv", "--print-units", "base",
           "--log-file", str(csv_path), "--metrics", ",".join(metrics),
           sys.executable, str(HERE / "profile_step.py"), "--cells", str(cells)]
    return subprocess.run(cmd).returncode


def short(name: str) -> str:
    """A Warp kernel's name without the module prefix and the CUDA suffix Warp adds."""
    return re.sub(r"^build__locals__|_cuda_kernel_forward.*$", "", name)


def read_kernels(text: str) -> list[dict]:
    """Per kernel launch, in launch order: its name and every counter in base units (seconds, bytes, sectors, %)."""
    lines = text.splitlines()
    start = next((k for k, line in enumerate(lines) if line.startswith('"ID"')), None)
    if start is None:
        raise ValueError("no ncu CSV table (a line starting with \"ID\") in the file")
    kernels: dict[str, dict] = {}
    for row in csv.DictReader(io.StringIO("\n".join(lines[start:]))):
        k = kernels.setdefault(row["ID"], {"name": short(row["Kernel Name"])})
        unit = row["Metric Unit"]
        if unit not in UNITS:
            raise ValueError(f"unit {unit!r} of {row['Metric Name']} is not one this script converts")
        k[row["Metric Name"]] = float(row["Metric Value"].replace(",", "")) * UNITS[unit]
    out = [kernels[i] for i in sorted(kernels, key=int)]
    for k in out:
        k["dram_bytes"] = k["dram__bytes_read.sum"] + k["dram__bytes_write.sum"]
    return out


def read_log(text: str) -> list[dict]:
    """``read_kernels`` for ncu's text log: time, L2 and DRAM throughput (% of peak), L2 hit rate and, from the DRAM
    throughput in bytes/s, the DRAM bytes; no sector counts."""
    kernels = []
    for line in text.splitlines():
        if m := LAUNCH.match(line):
            kernels.append({"name": short(m.group(1)), "lts__t_sectors.sum": math.nan})
        elif kernels and (m := ROW.match(line)) and m.group(1) in SECTION_ROWS and m.group(2) in UNITS:
            key = SECTION_ROWS[m.group(1)]
            if key == "dram_bytes_per_s" and m.group(2) == "%":
                continue  # the SpeedOfLight section's "Memory Throughput" is a percentage of the busiest unit
            kernels[-1][key] = float(m.group(3).replace(",", "")) * UNITS[m.group(2)]
    if not kernels:
        raise ValueError("no kernel launches (a line 'name (grid)x(block), Context ...') in the log")
    for k in kernels:
        k["dram_bytes"] = k.pop("dram_bytes_per_s", math.nan) * k["gpu__time_duration.sum"]
    return kernels


def read_saved(path: Path) -> list[dict]:
    """A saved run: ncu's CSV (``read_kernels``) or its text log (``read_log``)."""
    text = path.read_text()
    return read_kernels(text) if any(line.startswith('"ID"') for line in text.splitlines()) else read_log(text)


def ceiling(kernels: list[dict], floor_bytes: float, copy_Bps: float, node_evals: float) -> dict:
    """The step's measured time and its time with each kernel at the L2's (DRAM's) peak: a kernel at u % of a unit's
    peak for d seconds needs at least d u / 100 there. Fractions are of the copy roofline by the floor's bytes."""
    t = sum(k["gpu__time_duration.sum"] for k in kernels)
    t_l2 = sum(busy_s(k) for k in kernels)
    t_dram = sum(k["gpu__time_duration.sum"] * k["dram__throughput.avg.pct_of_peak_sustained_elapsed"] / 100
                 for k in kernels)
    t_target = floor_bytes / (0.5 * copy_Bps)  # the step time of 50 % of the roofline
    l2_bytes = SECTOR * sum(k["lts__t_sectors.sum"] for k in kernels)
    dram_bytes = sum(k["dram_bytes"] for k in kernels)
    return dict(step_s=t, steps_per_s=1 / t, fraction=floor_bytes / t / copy_Bps,
                l2_step_s=t_l2, l2_steps_per_s=1 / t_l2, l2_fraction=floor_bytes / t_l2 / copy_Bps,
                dram_step_s=t_dram, dram_fraction=floor_bytes / t_dram / copy_Bps, target_step_s=t_target,
                l2_bytes=l2_bytes, l2_bytes_per_node=l2_bytes / node_evals, dram_bytes=dram_bytes,
                floor_bytes=floor_bytes)


def report(kernels: list[dict], c: dict, nodes_per_eval: float, model: list[float]) -> str:
    """A row per kernel (its traffic per patch node of its evaluation, and the L2's throughput that the bytes
    ``requested_bytes`` models imply: model bytes / (time x L2 % of peak)), then the step and its ceilings."""
    out = [f"{'kernel':34} {'us':>8} {'L2 %':>6} {'DRAM %':>7} {'hit %':>6} {'L2 B/node':>10} "
           f"{'rd':>6} {'wr':>6} {'red':>6} {'atom':>6} {'DRAM MB':>8} {'model MB':>9} {'TB/s':>5}"]
    for k, b in zip(kernels, model if len(model) == len(kernels) else [math.nan] * len(kernels)):
        busy = busy_s(k)
        sectors = {op: k.get(f"lts__t_sectors_op_{op}.sum", math.nan) * SECTOR / nodes_per_eval
                   for op in ("read", "write", "red", "atom")}
        out.append(f"{k['name'][:34]:34} {1e6 * k['gpu__time_duration.sum']:8.1f} "
                   f"{k['lts__throughput.avg.pct_of_peak_sustained_elapsed']:6.1f} "
                   f"{k['dram__throughput.avg.pct_of_peak_sustained_elapsed']:7.1f} "
                   f"{k.get('lts__t_sector_hit_rate.pct', math.nan):6.1f} "
                   f"{k['lts__t_sectors.sum'] * SECTOR / nodes_per_eval:10.1f} "
                   + " ".join(f"{sectors[op]:6.1f}" for op in ("read", "write", "red", "atom"))
                   + f" {k['dram_bytes'] / 1e6:8.1f} {b / 1e6:9.1f} {b / busy / 1e12:5.2f}")
    out += [
        f"step: {1e6 * c['step_s']:.1f} us = {c['steps_per_s']:.1f} steps/s, {100 * c['fraction']:.1f} % of the roofline "
        f"(floor {c['floor_bytes'] / 1e9:.3f} GB a step)",
        f"DRAM moved {c['dram_bytes'] / 1e9:.3f} GB a step; L2 sectors {c['l2_bytes'] / 1e9:.3f} GB a step, "
        f"{c['l2_bytes_per_node']:.1f} B per patch-node evaluation",
        f"every kernel at the L2's peak: {1e6 * c['l2_step_s']:.1f} us = {c['l2_steps_per_s']:.1f} steps/s, "
        f"{100 * c['l2_fraction']:.1f} % of the roofline",
        f"every kernel at DRAM's peak: {1e6 * c['dram_step_s']:.1f} us, {100 * c['dram_fraction']:.1f} % of the roofline",
        f"50 % of the roofline needs {1e6 * c['target_step_s']:.1f} us a step"]
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=14336)
    ap.add_argument("--csv", type=Path, default=None, help="where ncu's CSV goes (default ncu_<cells>.csv)")
    ap.add_argument("--from-csv", type=Path, default=None, help="read a saved CSV instead of running ncu")
    ap.add_argument("--from-log", type=Path, default=None, help="read ncu's text log (SpeedOfLight section) instead")
    ap.add_argument("--patch", type=int, default=None, help="the patch side of the profiled run (default the preset's)")
    ap.add_argument("--copy-GBps", type=float, default=None, help="the copy roofline (default: measured here)")
    ap.add_argument("--fit-with", type=Path, nargs="*", default=[],
                    help="other saved runs of this scene (ncu logs or CSVs): fit the L2's work to requested and DRAM "
                         "bytes over all of them (fit_l2_work)")
    ap.add_argument("--lattice-accesses", type=float, default=None,
                    help="with --fit-with: the step if each node's site were gathered and reduced this often "
                         "(cell_locality.py --group), at this run's DRAM bytes")
    ap.add_argument("--rate-sums-bytes", type=int, default=None, choices=(16, 8, 4),
                    help="with --fit-with: the step if each rate kernel pulled this many sector bytes of the sums a "
                         "node (requested_bytes' rate_sums), at this run's DRAM bytes")
    ap.add_argument("--fuse-forces", action="store_true",
                    help="with --fit-with: the step of a J = 0 scene with each force fused into its rate kernel "
                         "(requested_bytes' fused), at the DRAM bytes of this run's rate kernels alone")
    args = ap.parse_args(argv)
    import bench

    if args.patch and not (args.from_csv or args.from_log):
        sys.exit("l2_ceiling: --patch describes a saved run (--from-csv, --from-log); a live run profiles the "
                 f"paper preset's patch, {bench.PAPER['patch']}")
    P = args.patch or bench.PAPER["patch"]
    L = bench.paper_side(args.cells)
    path = args.from_csv or args.csv or Path(f"ncu_{args.cells}.csv")
    live = args.from_csv is None and args.from_log is None
    if live and shutil.which("ncu") is None:
        sys.exit("l2_ceiling: no ncu on the PATH; run it on the GPU machine, or read a saved run with --from-csv/--from-log")
    if not live and args.copy_GBps is None:
        sys.exit("l2_ceiling: a saved run needs the card's copy bandwidth: give --copy-GBps (bench.py prints it)")
    if live:
        if run_ncu(args.cells, path, CORE + EXTRA) != 0:
            print("l2_ceiling: ncu failed with the full counter list; again with the core counters", flush=True)
            if run_ncu(args.cells, path, CORE) != 0:
                sys.exit(f"l2_ceiling: ncu failed; see {path}")
    if args.copy_GBps is None:
        import warp as wp

        copy_Bps = bench.copy_bandwidth(wp.get_device("cuda"))
    else:
        copy_Bps = args.copy_GBps * 1e9
    kernels = read_saved(args.from_log or path)
    nodes = args.cells * P * P
    floor = bench.min_bytes_per_step(args.cells, P, L, 4, 2)
    print(f"{args.cells} cells, L = {L}, P = {P}, Heun, float32; copy {copy_Bps / 1e9:.0f} GB/s; "
          f"L2 B/node: sector bytes per patch node of one evaluation; model MB: requested_bytes, and TB/s: the L2's "
          f"peak it implies")
    model = requested_bytes(args.cells, P, L)
    c = ceiling(kernels, floor, copy_Bps, 2 * nodes)
    print(report(kernels, c, nodes, model))
    what_if = args.lattice_accesses is not None or args.fuse_forces or args.rate_sums_bytes  # not built, by the fit
    if what_if and not args.fit_with:
        sys.exit("l2_ceiling: --lattice-accesses, --fuse-forces and --rate-sums-bytes need the fit: give --fit-with "
                 "and another saved run of this scene")
    if args.fit_with:
        runs = [(kernels, model)] + [(read_saved(path), model) for path in args.fit_with]
        if any(len(k) != len(model) for k, _ in runs):
            sys.exit(f"l2_ceiling: the fit needs one Heun step per run, {len(model)} launches (forces, predictor, "
                     f"forces, corrector); a run here has {[len(k) for k, _ in runs]}")
        a, b, residual = fit_l2_work(runs)
        print(f"fit over {len(runs)} runs: the L2 works through requested bytes at {a / 1e12:.2f} TB/s and DRAM bytes "
              f"at {b / 1e12:.2f} TB/s (largest residual {100 * residual:.1f} % of a kernel's time at the L2's peak)")
        if what_if:
            u = 1.0 if args.lattice_accesses is None else args.lattice_accesses
            fewer = requested_bytes(args.cells, P, L, u, args.fuse_forces, args.rate_sums_bytes or 16)
            dram = kernels[1::2] if args.fuse_forces else kernels  # a fused kernel moves at least its rate kernel's
            t = sum(r / a + k["dram_bytes"] / b for r, k in zip(fewer, dram))
            what = "; each force fused into its rate kernel (J = 0)" if args.fuse_forces else ""
            if args.rate_sums_bytes:
                what += f"; a rate kernel pulling {args.rate_sums_bytes} B of the sums a node"
            print(f"lattice gathered and reduced {u:g} times per node{what}: at the L2's peak "
                  f"{1e6 * t:.1f} us = {100 * floor / t / copy_Bps:.1f} % of the roofline ({c['l2_step_s'] / t:.2f} x "
                  f"less L2 work); at this run's {100 * c['l2_step_s'] / c['step_s']:.0f} % of that peak "
                  f"{100 * floor / (t * c['step_s'] / c['l2_step_s']) / copy_Bps:.1f} %")


if __name__ == "__main__":
    main()
