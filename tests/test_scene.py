"""Scene files: defaults, presets, round trips and >= 30 malformed inputs."""

import os

import pytest

from warpcell.errors import SceneError, WarpcellError
from warpcell.scene import (
    SCHEMA,
    apply_overrides,
    default_scene,
    list_presets,
    load_preset,
    load_scene,
    loads_scene,
    scene_to_toml,
    validate_scene,
)


def write(tmp_path, text, name="scene.toml"):
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text)
    return p


# --------------------------------------------------------------------------- good inputs


def test_defaults_fill_everything(tmp_path):
    s = load_scene(write(tmp_path, "[lattice]\nLx = 64\n"))
    d = default_scene()
    d["lattice"]["Lx"] = 64
    assert s == d
    assert set(s) == set(SCHEMA)
    for sec, keys in SCHEMA.items():
        assert set(s[sec]) == set(keys)


def test_int_accepted_for_float_and_converted(tmp_path):
    s = load_scene(write(tmp_path, "[model]\nR = 9\nzeta = -1\n"))
    assert s["model"]["R"] == 9.0 and isinstance(s["model"]["R"], float)
    assert isinstance(s["model"]["zeta"], float)


def test_comments_only_file_is_defaults(tmp_path):
    assert load_scene(write(tmp_path, "# nothing but a comment\n[model]\n")) == default_scene()


@pytest.mark.parametrize("name", ["bend", "splay", "paper"])
def test_presets_load_and_round_trip(name, tmp_path):
    assert name in list_presets()
    s = load_preset(name)
    assert loads_scene(scene_to_toml(s)) == s
    assert load_scene(write(tmp_path, scene_to_toml(s))) == s


def test_preset_values():
    b, sp, p = load_preset("bend"), load_preset("splay"), load_preset("paper")
    assert b["model"]["zeta"] > 0 > sp["model"]["zeta"]
    assert b["lattice"] == {"Lx": 64, "Ly": 64} and not b["cells"]["random_angles"]
    assert p["lattice"] == {"Lx": 400, "Ly": 400} and p["cells"]["N"] == 896
    assert p["model"] == dict(R=8.0, **{"lambda": 4.0}, gamma=0.05, mu=10.0, kappa=0.2, xi=1.0,
                              zeta=0.01, K=2e-5, J=4e-3)
    assert p["run"]["t_relax"] == 200.0 and p["run"]["t_run"] == 15000.0
    assert not p["output"]["stress"] and b["output"]["stress"]  # the paper run's frames leave sigma out (rebuilt on reading)


def test_presets_document_departures():
    from importlib import resources

    for name in list_presets():
        text = resources.files("warpcell.scenes").joinpath(f"{name}.toml").read_text()
        assert "mu = 0.03" in text and "lambda = 8" in text, name


def test_preset_key_with_override(tmp_path):
    s = load_scene(write(tmp_path, 'preset = "bend"\n[model]\nzeta = 0.05\n'))
    ref = load_preset("bend")
    ref["model"]["zeta"] = 0.05
    assert s == ref


def test_round_trip_custom(tmp_path):
    s = apply_overrides(default_scene(), ["model.zeta=-3e-4", "run.device='cuda:2'",
                                          "cells.init=\"triangular\"", "cells.patch=41",
                                          "cells.random_angles=true"])
    assert s["run"]["device"] == "cuda:2" and s["cells"]["patch"] == 41
    assert loads_scene(scene_to_toml(s)) == s


def test_overrides_do_not_mutate_and_accept_bare_strings():
    s = default_scene()
    t = apply_overrides(s, ["model.zeta=0.02", "run.device=cuda:1", "numerics.integrator=euler"])
    assert s == default_scene()
    assert t["model"]["zeta"] == 0.02 and t["run"]["device"] == "cuda:1"
    assert t["numerics"]["integrator"] == "euler"


def test_validate_scene_on_dict():
    assert validate_scene({"model": {"zeta": 1}})["model"]["zeta"] == 1.0
    assert issubclass(SceneError, WarpcellError)


# --------------------------------------------------------------------------- malformed files

# (file text, substrings that must all appear in the one-line message)
BAD_FILES = [
    ("[model]\nzetta = 0.1\n", ["model.zetta", "did you mean 'zeta'"]),
    ("[model]\nlamda = 4\n", ["model.lamda", "did you mean 'lambda'"]),
    ("[model]\ngama = 0.1\n", ["model.gama", "did you mean 'gamma'"]),
    ("[lattice]\nLX = 64\n", ["lattice.LX", "did you mean 'Lx'"]),
    ("[latice]\nLx = 64\n", ["[latice]", "did you mean 'lattice'"]),
    ("[modle]\nR = 8\n", ["[modle]", "did you mean 'model'"]),
    ("[numerics]\nintegrater = 'heun'\n", ["numerics.integrater", "did you mean 'integrator'"]),
    ("[output]\nframe_evry = 5.0\n", ["output.frame_evry", "did you mean 'frame_every'"]),
    ("[model]\nLx = 64\n", ["model.Lx", "lattice.Lx"]),
    ("Lx = 64\n", ["'Lx'", "lattice.Lx"]),
    ("[model]\nfoo = 1\n", ["model.foo", "keys of [model]"]),
    ("[stuff]\nfoo = 1\n", ["[stuff]", "sections are"]),
    ("[lattice]\nLx = -10\n", ["lattice.Lx", "-10", ">= 8"]),
    ("[lattice]\nLy = 4\n", ["lattice.Ly", "4", ">= 8"]),
    ("[cells]\nN = 0\n", ["cells.N", ">= 1"]),
    ("[lattice]\nLx = 64.0\n", ["lattice.Lx", "64.0", "a float", "integer"]),
    ("[cells]\nN = 16.5\n", ["cells.N", "16.5", "integer"]),
    ("[cells]\nN = true\n", ["cells.N", "true", "a boolean"]),
    ("[model]\nR = true\n", ["model.R", "a boolean"]),
    ("[model]\nR = \"8\"\n", ["model.R", "\"8\"", "a string"]),
    ("[model]\nR = 0\n", ["model.R", "> 0"]),
    ("[model]\nR = -8.0\n", ["model.R", "-8.0", "> 0"]),
    ("[model]\ngamma = -0.1\n", ["model.gamma", ">= 0"]),
    ("[model]\nzeta = nan\n", ["model.zeta", "not finite"]),
    ("[model]\nK = inf\n", ["model.K", "not finite"]),
    ("[numerics]\ndt = 0\n", ["numerics.dt", "> 0"]),
    ("[numerics]\nintegrator = \"rk4\"\n", ["numerics.integrator", "rk4", "heun"]),
    ("[numerics]\nprecision = \"float16\"\n", ["numerics.precision", "float16", "float32"]),
    ("[numerics]\nstencil = \"7pt\"\n", ["numerics.stencil", "7pt", "5pt"]),
    ("[cells]\ninit = \"grid\"\n", ["cells.init", "grid", "triangular"]),
    ("[cells]\nrandom_angles = 1\n", ["cells.random_angles", "true or false"]),
    ("[cells]\npatch = 4\n", ["cells.patch", "odd"]),
    ("[cells]\npatch = 24\n", ["cells.patch", "24", "odd"]),
    ("[cells]\npatch = 101\n", ["cells.patch", "101", "lattice"]),
    ("[cells]\npatch_max = 40\n", ["cells.patch_max", "40", "odd"]),
    ("[cells]\npatch = 41\npatch_max = 31\n", ["cells.patch_max", "31", "between cells.patch (41)"]),
    ("[cells]\npatch_max = 101\n", ["cells.patch_max", "101", "shorter side (100)"]),
    ("[run]\ndevice = \"gpu\"\n", ["run.device", "gpu", "cuda:N"]),
    ("[run]\ndevice = \"cuda:x\"\n", ["run.device", "cuda:x"]),
    ("[run]\ndevice = \"cuda:-1\"\n", ["run.device", "cuda:-1"]),
    ("[run]\nseed = -1\n", ["run.seed", ">= 0"]),
    ("[run]\nt_run = -5\n", ["run.t_run", ">= 0"]),
    ("[output]\ncheck_every = 0\n", ["output.check_every", ">= 1"]),
    ("[output]\nframe_every = 0.0\n", ["output.frame_every", "> 0"]),
    ("[checks]\narea_min = 1.5\n", ["checks.area_min", "(0, 1)"]),
    ("[checks]\narea_max = 0.5\n", ["checks.area_max", "> 1"]),
    ("[checks]\nphi_min = 2.0\n", ["checks.phi_min", "phi_max"]),
    ("[checks]\nedge_max = 0\n", ["checks.edge_max", "(0, 1)"]),
    ("model = 3\n", ["'model'", "section"]),
    ("[model]\nR = [8, 9]\n", ["model.R", "an array"]),
    ("[model\nR = 8\n", ["invalid TOML"]),
    ("[model]\nR = \n", ["invalid TOML"]),
    ("[model]\nR = 8\nR = 9\n", ["invalid TOML"]),
    ("", ["empty"]),
    ("   \n\n\t\n", ["empty"]),
    ('preset = "nosuch"\n', ["unknown preset", "nosuch", "bend"]),
    ('preset = "bnd"\n', ["unknown preset", "did you mean 'bend'"]),
    ("preset = 3\n", ["preset", "preset name"]),
    ('prest = "bend"\n', ["'prest'", "did you mean 'preset'"]),
]


@pytest.mark.parametrize("text,needles", BAD_FILES, ids=[f"bad{i}" for i in range(len(BAD_FILES))])
def test_bad_scene_files(tmp_path, text, needles):
    p = write(tmp_path, text)
    with pytest.raises(SceneError) as ei:
        load_scene(p)
    msg = str(ei.value)
    assert "\n" not in msg and msg.strip() == msg and msg
    for n in needles:
        assert n in msg, (n, msg)


BINARY = [
    bytes(range(256)) * 4,
    b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR",
    b"\xff\xfe[\x00m\x00",
    b"[model]\nR = \xe9\n",
]


@pytest.mark.parametrize("data", BINARY, ids=[f"bin{i}" for i in range(len(BINARY))])
def test_binary_garbage(tmp_path, data):
    with pytest.raises(SceneError) as ei:
        load_scene(write(tmp_path, data))
    msg = str(ei.value)
    assert "\n" not in msg and ("binary" in msg or "UTF-8" in msg or "invalid TOML" in msg)


def test_directory(tmp_path):
    with pytest.raises(SceneError, match="is a directory"):
        load_scene(tmp_path)


def test_missing_file(tmp_path):
    with pytest.raises(SceneError, match="not found") as ei:
        load_scene(tmp_path / "nope.toml")
    assert "nope.toml" in str(ei.value)


def test_bad_load_preset():
    with pytest.raises(SceneError, match="did you mean 'paper'"):
        load_preset("papr")


BAD_OVERRIDES = [
    ("model.zetta=0.1", ["model.zetta", "did you mean 'zeta'"]),
    ("zeta=0.1", ["'zeta'", "model.zeta"]),
    ("model.zeta", ["section.key=value"]),
    ("model.zeta=", ["no value", "model.zeta"]),
    ("lattice.Lx=64.5", ["lattice.Lx", "integer"]),
    ("lattice.Lx=abc", ["not a TOML literal", "lattice.Lx"]),
    ("lattice.Lx=4", ["lattice.Lx", ">= 8"]),
    ("run.device=gpu0", ["run.device", "gpu0"]),
    ("modl.zeta=1", ["modl", "did you mean 'model'"]),
    ("a.b.c=1", ["a.b.c", "section.key"]),
    ("cells.N=true", ["cells.N", "a boolean"]),
]


@pytest.mark.parametrize("item,needles", BAD_OVERRIDES, ids=[f"set{i}" for i in range(len(BAD_OVERRIDES))])
def test_bad_overrides(item, needles):
    with pytest.raises(SceneError) as ei:
        apply_overrides(default_scene(), [item])
    msg = str(ei.value)
    assert "\n" not in msg
    for n in needles:
        assert n in msg, (n, msg)


def test_unreadable_file(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root can read anything")
    p = write(tmp_path, "[model]\n")
    p.chmod(0)
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(p)


def test_format_doc_lists_every_key():
    doc = open(os.path.join(os.path.dirname(__file__), "..", "docs", "FORMAT.md")).read()
    for sec, keys in SCHEMA.items():
        for k, spec in keys.items():
            assert f"`{sec}.{k}`" in doc, f"{sec}.{k} missing from docs/FORMAT.md"
