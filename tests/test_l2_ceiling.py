"""scripts/l2_ceiling.py: it reads Nsight Compute's CSV (units converted to base units, launches in order) and its
ceiling is the step time with each kernel at the L2's peak, sum(d u / 100)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import l2_ceiling  # noqa: E402

HEADER = ('"ID","Process ID","Process Name","Host Name","Kernel Name","Context","Stream","Block Size","Grid Size",'
          '"Device","CC","Section Name","Metric Name","Metric Unit","Metric Value"')


def row(kid, name, metric, unit, value):
    return (f'"{kid}","1","python3","host","{name}","1","7","(128, 1, 1)","(14336, 1, 1)","0","9.0","Command line '
            f'profiler metrics","{metric}","{unit}","{value}"')


def ncu_csv(kernels):
    lines = ["==PROF== Connected to process 1", HEADER]
    for kid, (name, d_us, l2, dram, sectors) in enumerate(kernels):
        lines += [row(kid, name, "gpu__time_duration.sum", "usecond", d_us),
                  row(kid, name, "lts__throughput.avg.pct_of_peak_sustained_elapsed", "%", l2),
                  row(kid, name, "dram__throughput.avg.pct_of_peak_sustained_elapsed", "%", dram),
                  row(kid, name, "dram__bytes_read.sum", "Mbyte", "100"),
                  row(kid, name, "dram__bytes_write.sum", "byte", "1,000,000"),
                  row(kid, name, "lts__t_sectors.sum", "Msector", sectors)]
    return "\n".join(lines) + "\n"


def test_reads_every_launch_in_order_in_base_units():
    text = ncu_csv([("forces", "200", "75", "30", "10"), ("rate_update", "400", "50", "40", "20")] * 6)
    kernels = l2_ceiling.read_kernels(text)
    assert [k["name"] for k in kernels] == ["forces", "rate_update"] * 6
    assert kernels[1]["gpu__time_duration.sum"] == pytest.approx(400e-6)
    assert kernels[0]["dram__bytes_read.sum"] == 100e6 and kernels[0]["dram__bytes_write.sum"] == 1e6
    assert kernels[1]["lts__t_sectors.sum"] == 20e6


def test_the_ceiling_is_each_kernel_at_the_l2_peak():
    kernels = l2_ceiling.read_kernels(ncu_csv([("forces", "200", "75", "30", "10"), ("rate_update", "400", "50", "40", "20")]))
    c = l2_ceiling.ceiling(kernels, floor_bytes=1e9, copy_Bps=3e12, node_evals=1e7)
    assert c["step_s"] == pytest.approx(600e-6)
    assert c["l2_step_s"] == pytest.approx(200e-6 * 0.75 + 400e-6 * 0.5)
    assert c["dram_step_s"] == pytest.approx(200e-6 * 0.3 + 400e-6 * 0.4)
    assert c["l2_fraction"] == pytest.approx(1e9 / 350e-6 / 3e12)
    assert c["l2_bytes_per_node"] == pytest.approx(32 * 30e6 / 1e7)
    assert c["target_step_s"] == pytest.approx(1e9 / 1.5e12)


def test_refuses_a_file_without_the_table_and_an_unknown_unit():
    with pytest.raises(ValueError, match="no ncu CSV table"):
        l2_ceiling.read_kernels("==PROF== nothing profiled\n")
    with pytest.raises(ValueError, match="furlong"):
        l2_ceiling.read_kernels("\n".join([HEADER, row(0, "k", "gpu__time_duration.sum", "furlong", "1")]))


LOG = """  build__locals__force_and_torque_ac9c27a4_cuda_kernel_forward (14336, 1, 1)x(256, 1, 1), Context 1, Stream 13, Device 0, CC 9.0
    Section: GPU Speed Of Light Throughput
    Memory Throughput                 %        64.46
    DRAM Throughput                   %        30.22
    Duration                         us       202.66
    L2 Cache Throughput               %        70.43
    Section: Memory Workload Analysis
    Memory Throughput                          Tbyte/s         1.01
    L2 Hit Rate                                      %        76.44
  build__locals__rate_update_4ff9b2f0_cuda_kernel_forward (14336, 1, 1)x(256, 1, 1), Context 1, Stream 13, Device 0, CC 9.0
    DRAM Throughput                   %        38.53
    Duration                         ms         0.35
    L2 Cache Throughput               %        79.27
    Memory Throughput                          Gbyte/s      1,290
"""


def test_reads_the_text_log_of_the_speed_of_light_section():
    kernels = l2_ceiling.read_log("    force_and_torque    2/step    476.9 us/step\n" + LOG)
    assert [k["name"] for k in kernels] == ["force_and_torque_ac9c27a4", "rate_update_4ff9b2f0"]
    forces, rates = kernels
    assert forces["gpu__time_duration.sum"] == pytest.approx(202.66e-6)
    assert forces["lts__throughput.avg.pct_of_peak_sustained_elapsed"] == 70.43
    assert forces["dram__throughput.avg.pct_of_peak_sustained_elapsed"] == 30.22  # not the 64.46 of the busiest unit
    assert forces["dram_bytes"] == pytest.approx(1.01e12 * 202.66e-6)
    assert rates["gpu__time_duration.sum"] == pytest.approx(0.35e-3) and rates["dram_bytes"] == pytest.approx(1.29e12 * 0.35e-3)
    c = l2_ceiling.ceiling(kernels, floor_bytes=0.71e9, copy_Bps=3.004e12, node_evals=1.0)
    assert c["l2_step_s"] == pytest.approx(202.66e-6 * 0.7043 + 0.35e-3 * 0.7927)


def test_requested_bytes_scale_only_the_lattice_term_with_its_accesses():
    cells, P, L = 100, 41, 160
    full, none = (l2_ceiling.requested_bytes(cells, P, L, a) for a in (1.0, 0.0))
    per_node = [(f - n) / (cells * P * P) for f, n in zip(full, none)]
    assert per_node == pytest.approx([16 + 8, 16 + 8 + 16] * 2)  # forces, predictor, forces, corrector
    # without the lattice: phi once per forces kernel; the predictor reads phi, writes phi* and reads it back, the
    # corrector also reads y0; each rate kernel zeroes one set of lattice fields (28 B a site)
    assert [n / (cells * P * P) for n in none[::2]] == pytest.approx([4, 4])
    assert [n - 28 * L * L for n in none[1::2]] == pytest.approx([12 * cells * P * P, 16 * cells * P * P])


def test_the_rate_kernels_sums_bytes_change_only_their_rows():
    """The sums' layouts of docs/results/session29: a rate kernel's sums gather pulls 8 or 4 B a node instead of 16;
    the forces, which read all four sums, stay."""
    cells, P, L = 100, 41, 160
    nodes = cells * P * P
    vector = l2_ceiling.requested_bytes(cells, P, L)
    for b in (8, 4):
        planes = l2_ceiling.requested_bytes(cells, P, L, rate_sums=b)
        assert planes[::2] == vector[::2]
        assert planes[1::2] == pytest.approx([v - (16 - b) * nodes for v in vector[1::2]])


def test_fused_forces_move_the_same_phi_bytes_and_drop_the_velocity_and_one_sums_gather():
    """J = 0 fusion (one kernel per evaluation): without the lattice it requests what the two kernels did together;
    with it, 32 B a node fewer: the forces' gather (16) and velocity reduction (8) and the rate's velocity gather."""
    cells, P, L = 100, 41, 160
    nodes = cells * P * P
    for u in (0.0, 1.0, 0.5):
        apart, fused = (l2_ceiling.requested_bytes(cells, P, L, u, f) for f in (False, True))
        assert len(fused) == 2
        pairs = [apart[0] + apart[1], apart[2] + apart[3]]
        assert fused == pytest.approx([p - 32 * u * nodes for p in pairs])


def test_the_byte_model_implies_one_l2_throughput_for_every_kernel_of_session_12():
    """The model fits the counters: each kernel's modelled bytes over its time at the L2's measured share of peak
    come out at one rate (H100, 14 336 cells, P = 45), as they would if the L2's work were those bytes."""
    log = Path(__file__).resolve().parents[1] / "docs/results/h100-2026-12-14-session12/call1/ncu_curve.log"
    kernels = l2_ceiling.read_log(log.read_text())
    model = l2_ceiling.requested_bytes(14336, 45, 1600)
    rates = [b / l2_ceiling.busy_s(k) for k, b in zip(kernels, model)]
    assert len(kernels) == 4
    assert max(rates) / min(rates) < 1.1


def test_the_fit_recovers_the_rates_it_was_made_with():
    a, b = 7e12, 5e12
    model = [1e9, 2e9, 1e9, 3e9]
    runs = []
    for dram in ([0.2e9, 0.5e9, 0.2e9, 0.6e9], [0.7e9, 1.5e9, 0.7e9, 1.7e9]):
        kernels = [{"gpu__time_duration.sum": 2 * (r / a + d / b), "lts__throughput.avg.pct_of_peak_sustained_elapsed": 50.0,
                    "dram_bytes": d} for r, d in zip(model, dram)]
        runs.append((kernels, model))
    fit_a, fit_b, residual = l2_ceiling.fit_l2_work(runs)
    assert fit_a == pytest.approx(a) and fit_b == pytest.approx(b) and residual < 1e-9
