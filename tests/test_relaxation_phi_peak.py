"""scripts/relaxation_phi_peak.py: at the paper's packing a gamma = 0.01 tissue relaxes past MODEL.md's phi = 1.5 and
does so at any dt, the evidence docs/FIGURES.md gives for the figure scripts' --phi-max."""

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "relaxation_phi_peak.py"


def test_weak_tension_overshoots_phi_1_5_the_same_at_two_time_steps(capsys):
    spec = importlib.util.spec_from_file_location("relaxation_phi_peak", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--lattice", "64", "--gammas", "0.01", "--dts", "0.2,0.1", "--t-relax", "20",
                     "--every", "10"]) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("gamma=")]
    peaks = [[float(v) for v in ln.split(": ")[1].split(" (")[0].split()] for ln in lines]
    assert len(peaks) == 2 and all(len(p) == 2 for p in peaks)
    assert max(peaks[0]) > 1.5  # past the blow-up bound, with the range check off
    assert peaks[0] == peaks[1]  # three digits alike at dt = 0.2 and 0.1: the model's trajectory, not the scheme's
