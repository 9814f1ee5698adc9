"""Scene files: TOML -> a validated, fully-defaulted nested dict.

A scene is a TOML file with the sections of :data:`SCHEMA` (see ``docs/FORMAT.md``). Every
key is optional; missing keys take their defaults. An optional top-level ``preset = "name"``
starts from the shipped preset ``warpcell/scenes/<name>.toml``; the file's keys override it.

Public API::

    load_scene(path) -> dict                 # read, validate, default
    validate_scene(raw, source="scene") -> dict
    default_scene() -> dict
    apply_overrides(scene, ["model.zeta=0.02", ...]) -> dict   # the CLI's --set
    scene_to_toml(scene) -> str              # round-trips through load/validate
    SWEEP_SECTION                            # "sweep": the optional [sweep] section (warpcell.sweep)
    list_presets() -> list[str]
    load_preset(name) -> dict

An optional ``[sweep]`` section (``replicas = R`` and parameter axes ``"model.zeta" = [...]`` or
``{start, stop, num, log}``) is validated here into a normalised form, ``{"replicas": R,
"section.key": [values, ...], ...}``, stored as ``scene["sweep"]``; a scene without it has no
``"sweep"`` key. ``warpcell.sweep.expand_sweep`` turns it into runs (see ``docs/SWEEPS.md``).

Every problem raises :class:`warpcell.errors.SceneError` with a one-line message that names
the key as ``section.key``, the offending value and what is allowed.

This module does not import Warp: it works on plain dicts.
"""

from __future__ import annotations

import copy
import difflib
import json
import math
import os
import re
import tomllib
from dataclasses import dataclass
from importlib import resources
from typing import Any, Callable

from .errors import SceneError

__all__ = [
    "SCHEMA",
    "default_scene",
    "validate_scene",
    "load_scene",
    "loads_scene",
    "apply_overrides",
    "scene_to_toml",
    "list_presets",
    "load_preset",
]

_DEVICE_RE = re.compile(r"^(auto|cpu|cuda|cuda:[0-9]+)$")


@dataclass(frozen=True)
class Key:
    """One scene key: its type ('int', 'float', 'bool', 'str'), default and allowed values."""

    type: str
    default: Any
    allowed: str  # human-readable description of the allowed values
    check: Callable[[Any], bool] | None = None
    choices: tuple[str, ...] | None = None


def _gt(lo):
    return lambda v: v > lo


def _ge(lo):
    return lambda v: v >= lo


def _patch_ok(v):
    return v == 0 or (v >= 5 and v % 2 == 1)


#: section -> key -> Key. The order here is the order of scene_to_toml and docs/FORMAT.md.
SCHEMA: dict[str, dict[str, Key]] = {
    "lattice": {
        "Lx": Key("int", 100, "an integer >= 8", _ge(8)),
        "Ly": Key("int", 100, "an integer >= 8", _ge(8)),
    },
    "cells": {
        "N": Key("int", 36, "an integer >= 1", _ge(1)),
        "init": Key("str", "random", "one of 'random', 'triangular'", choices=("random", "triangular")),
        "random_angles": Key("bool", False, "true or false"),
        "patch": Key("int", 0, "0 (automatic) or an odd integer >= 5", _patch_ok),
        "patch_max": Key("int", 0, "0 (patches never grow) or an odd integer >= 5", _patch_ok),
    },
    "model": {
        "R": Key("float", 8.0, "a number > 0", _gt(0)),
        "lambda": Key("float", 4.0, "a number > 0", _gt(0)),
        "gamma": Key("float", 0.05, "a number >= 0", _ge(0)),
        "mu": Key("float", 3.0, "a number >= 0", _ge(0)),
        "kappa": Key("float", 0.2, "a number >= 0", _ge(0)),
        "xi": Key("float", 1.0, "a number > 0", _gt(0)),
        "zeta": Key("float", 0.0, "a finite number"),
        "K": Key("float", 2e-5, "a number >= 0", _ge(0)),
        "J": Key("float", 4e-3, "a finite number"),
    },
    "numerics": {
        "dt": Key("float", 0.1, "a number > 0", _gt(0)),
        "integrator": Key("str", "heun", "one of 'heun', 'euler', 'rkl2'", choices=("heun", "euler", "rkl2")),
        "stages": Key("int", 5, "an integer >= 2 (stages of rkl2)", _ge(2)),
        "precision": Key("str", "float32", "one of 'float32', 'float64'", choices=("float32", "float64")),
        "stencil": Key("str", "5pt", "one of '5pt', '9pt'", choices=("5pt", "9pt")),
        "deterministic": Key("bool", False, "true or false (CUDA: bit-exact reruns and restarts, slower)"),
    },
    "run": {
        "t_relax": Key("float", 200.0, "a number >= 0", _ge(0)),
        "t_run": Key("float", 1000.0, "a number >= 0", _ge(0)),
        "seed": Key("int", 1, "an integer >= 0", _ge(0)),
        "device": Key("str", "auto", "'auto', 'cpu', 'cuda' or 'cuda:N'", lambda v: bool(_DEVICE_RE.match(v))),
    },
    "output": {
        "frame_every": Key("float", 10.0, "a number > 0 (time units)", _gt(0)),
        "checkpoint_every": Key("float", 100.0, "a number > 0 (time units)", _gt(0)),
        "check_every": Key("int", 10, "an integer >= 1 (steps)", _ge(1)),
        # sigma = -P I - zeta Q (MODEL.md section 2): the stress fields are pressure, Qxx, Qxy and zeta again, a third
        # of a frame's bytes; false leaves them out of the trajectory (docs/FORMAT.md says how to rebuild them)
        "stress": Key("bool", True, "true or false (store sigma_xx, sigma_xy, sigma_yy in the trajectory)"),
    },
    "checks": {
        "area_min": Key("float", 0.1, "a number in (0, 1) (fraction of A0)", lambda v: 0 < v < 1),
        "area_max": Key("float", 2.0, "a number > 1 (fraction of A0)", _gt(1)),
        "phi_min": Key("float", -0.5, "a finite number"),
        "phi_max": Key("float", 1.5, "a finite number"),
        "edge_max": Key("float", 0.01, "a number in (0, 1)", lambda v: 0 < v < 1),
    },
}

_TOP_LEVEL_KEYS = ("preset",)
_MAX_SCENE_BYTES = 1 << 20


def default_scene() -> dict:
    """The fully-defaulted scene (a fresh dict each call)."""
    return {sec: {k: spec.default for k, spec in keys.items()} for sec, keys in SCHEMA.items()}


def _show(value: Any) -> str:
    """A short TOML-ish rendering of a value for messages."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        s = json.dumps(value, ensure_ascii=True)
    elif isinstance(value, dict):
        s = "a table"
    elif isinstance(value, list):
        s = repr(value)
    else:
        s = repr(value)
    return s if len(s) <= 60 else s[:57] + "..."


def _typename(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a float"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return type(value).__name__


def _all_keys() -> list[str]:
    return [f"{s}.{k}" for s, keys in SCHEMA.items() for k in keys]


def _suggest(name: str, candidates) -> str:
    cands = list(candidates)
    match = difflib.get_close_matches(name, cands, n=1, cutoff=0.6)
    if not match:
        lower = {c.lower(): c for c in cands}
        if name.lower() in lower:
            match = [lower[name.lower()]]
    return f"; did you mean '{match[0]}'?" if match else ""


def _where_else(key: str, exclude: str | None = None) -> str | None:
    """The section that owns ``key`` (exact or case-insensitive), if any other than ``exclude``."""
    for sec, keys in SCHEMA.items():
        if sec != exclude and key in keys:
            return sec
    for sec, keys in SCHEMA.items():
        for k in keys:
            if sec != exclude and k.lower() == key.lower():
                return f"{sec}.{k}"
    return None


def _check_value(sec: str, key: str, value: Any, spec: Key, src: str) -> Any:
    name = f"{sec}.{key}"
    shown = _show(value)
    if spec.type == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise SceneError(f"{src}: {name} = {shown} is {_typename(value)}; expected {spec.allowed}")
    elif spec.type == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(f"{src}: {name} = {shown} is {_typename(value)}; expected {spec.allowed}")
        value = float(value)
        if not math.isfinite(value):
            raise SceneError(f"{src}: {name} = {shown} is not finite; expected {spec.allowed}")
    elif spec.type == "bool":
        if not isinstance(value, bool):
            raise SceneError(f"{src}: {name} = {shown} is {_typename(value)}; expected true or false")
    elif spec.type == "str":
        if not isinstance(value, str):
            raise SceneError(f"{src}: {name} = {shown} is {_typename(value)}; expected {spec.allowed}")
    if spec.choices is not None and value not in spec.choices:
        raise SceneError(f"{src}: {name} = {shown} is not allowed; expected {spec.allowed}{_suggest(value, spec.choices)}")
    if spec.check is not None and not spec.check(value):
        raise SceneError(f"{src}: {name} = {shown} is out of range; expected {spec.allowed}")
    return value


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def validate_scene(raw: dict, source: str = "scene", *, _allow_preset: bool = True) -> dict:
    """Validate a raw (parsed-TOML) scene dict and return a fully-defaulted copy.

    ``raw`` may contain ``preset = "name"``: the preset is loaded first and ``raw`` overrides it.
    ``source`` prefixes every error message (normally the file name).
    """
    if not isinstance(raw, dict):
        raise SceneError(f"{source}: a scene must be a TOML table, got {_typename(raw)}")
    raw = dict(raw)
    if "preset" in raw:
        name = raw.pop("preset")
        if not _allow_preset:
            raise SceneError(f"{source}: preset = {_show(name)}: a preset file cannot itself name a preset")
        if not isinstance(name, str):
            raise SceneError(f"{source}: preset = {_show(name)} is {_typename(name)}; expected a preset name, one of {list_presets()}")
        base = _load_preset_raw(name, source)
        raw = _merge(base, raw)
    sweep = raw.pop(SWEEP_SECTION, None) if SWEEP_SECTION in raw else _NO_SWEEP
    out = default_scene()
    for sec, body in raw.items():
        if sec not in SCHEMA:
            if not isinstance(body, dict):
                owner = _where_else(sec)
                if owner is not None and "." not in owner:
                    hint = f"; did you mean '{owner}.{sec}' (under [{owner}])?"
                elif owner is not None:
                    hint = f"; did you mean '{owner}' (under [{owner.split('.')[0]}])?"
                else:
                    hint = _suggest(sec, list(_TOP_LEVEL_KEYS) + _all_keys())
                raise SceneError(f"{source}: unknown top-level key '{sec}'{hint}")
            raise SceneError(f"{source}: unknown section [{sec}]{_suggest(sec, SCHEMA)}; sections are {', '.join(SCHEMA)}")
        if not isinstance(body, dict):
            raise SceneError(f"{source}: '{sec}' = {_show(body)} must be a section ([{sec}]), not {_typename(body)}")
        for key, value in body.items():
            spec = SCHEMA[sec].get(key)
            if spec is None:
                hint = _suggest(key, SCHEMA[sec])
                if not hint:
                    owner = _where_else(key, exclude=sec)
                    if owner is not None:
                        hint = f"; did you mean '{owner}.{key}'?" if "." not in owner else f"; did you mean '{owner}'?"
                if not hint:
                    hint = f"; keys of [{sec}] are {', '.join(SCHEMA[sec])}"
                raise SceneError(f"{source}: unknown key '{sec}.{key}'{hint}")
            out[sec][key] = _check_value(sec, key, value, spec, source)
    _cross_checks(out, source)
    if sweep is not _NO_SWEEP:
        out[SWEEP_SECTION] = _validate_sweep(sweep, source)
    return out


# --------------------------------------------------------------------------- [sweep]

SWEEP_SECTION = "sweep"
_NO_SWEEP = object()
_RANGE_KEYS = ("start", "stop", "num", "log")
_SWEEP_OWN_KEYS = ("replicas",)


def _sweep_axis_spec(name: str, src: str) -> tuple[str, str, Key]:
    """``section.key`` of a sweep axis -> (section, key, spec); unknown names fail with a suggestion."""
    all_keys = _all_keys()
    if name.count(".") != 1:
        owner = _where_else(name)
        if owner is not None and "." not in owner:
            hint = f"; did you mean '{owner}.{name}'?"
        elif owner is not None:
            hint = f"; did you mean '{owner}'?"
        else:
            hint = _suggest(name, list(_SWEEP_OWN_KEYS) + all_keys)
        hint = hint or "; sweep axes are 'section.key' names such as 'model.zeta'"
        raise SceneError(f"{src}: unknown sweep key '{name}'{hint}")
    sec, key = name.split(".")
    if sec not in SCHEMA:
        raise SceneError(f"{src}: unknown sweep key '{name}'{_suggest(name, all_keys) or _suggest(sec, SCHEMA)}; "
                         f"sections are {', '.join(SCHEMA)}")
    spec = SCHEMA[sec].get(key)
    if spec is None:
        hint = _suggest(name, all_keys) or _suggest(key, SCHEMA[sec])
        if not hint:
            owner = _where_else(key, exclude=sec)
            hint = f"; did you mean '{owner}.{key}'?" if owner and "." not in owner else f"; keys of [{sec}] are {', '.join(SCHEMA[sec])}"
        raise SceneError(f"{src}: unknown sweep key '{name}'{hint}")
    return sec, key, spec


def _sweep_range(name: str, table: dict, spec: Key, src: str) -> list:
    """Values of a range table ``{start, stop, num[, log]}`` (both ends included)."""
    where = f"{src}: sweep '{name}'"
    if spec.type not in ("int", "float"):
        raise SceneError(f"{where} is a range table but {name} is a {spec.type} key; give a list of values")
    for k in table:
        if k not in _RANGE_KEYS:
            raise SceneError(f"{where}: unknown range key '{k}'{_suggest(k, _RANGE_KEYS)}; a range is {{start, stop, num, log}}")
    for k in ("start", "stop", "num"):
        if k not in table:
            raise SceneError(f"{where}: the range has no '{k}'; a range is {{start = a, stop = b, num = n}} (log = true optional)")
    start, stop, num, log = table["start"], table["stop"], table["num"], table.get("log", False)
    for k, v in (("start", start), ("stop", stop)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise SceneError(f"{where}.{k} = {_show(v)} is {_typename(v)}; expected a finite number")
    if isinstance(num, bool) or not isinstance(num, int) or num < 1:
        raise SceneError(f"{where}.num = {_show(num)} must be an integer >= 1")
    if not isinstance(log, bool):
        raise SceneError(f"{where}.log = {_show(log)} is {_typename(log)}; expected true or false")
    if log and not (start > 0 and stop > 0):
        raise SceneError(f"{where}: a log range needs start > 0 and stop > 0 (got start = {start!r}, stop = {stop!r})")
    if num == 1:
        values = [float(start)]
    elif log:
        a, b = math.log(start), math.log(stop)
        values = [math.exp(a + (b - a) * i / (num - 1)) for i in range(num)]
    else:
        values = [start + (stop - start) * i / (num - 1) for i in range(num)]
    # 12 significant digits: 0.1, not 0.10000000000000002 (stable run ids); the ends exactly as written
    values = [float(start)] + [float(f"{v:.12g}") for v in values[1:-1]] + ([float(stop)] if num > 1 else [])
    if spec.type == "int":
        ints = [round(v) for v in values]
        if any(abs(v - i) > 1e-9 * max(1.0, abs(v)) for v, i in zip(values, ints)):
            raise SceneError(f"{where}: {name} is an integer key but the range gives non-integer values "
                             f"{_show([float(v) for v in values])}; choose start, stop and num so the steps are whole, or give a list")
        return ints
    return values


def _validate_sweep(body: Any, source: str) -> dict:
    """The ``[sweep]`` section -> ``{"replicas": int, "section.key": [values], ...}`` (axes in file order)."""
    src = source
    if not isinstance(body, dict):
        raise SceneError(f"{src}: 'sweep' = {_show(body)} must be a section ([sweep]), not {_typename(body)}")
    # `model.zeta = [...]` (unquoted) parses as {"model": {"zeta": [...]}}: flatten it.
    flat: dict[str, Any] = {}
    for k, v in body.items():
        if k in SCHEMA and isinstance(v, dict) and not (set(v) & {"start", "stop", "num"}):
            for k2, v2 in v.items():
                flat[f"{k}.{k2}"] = v2
        else:
            flat[k] = v
    out: dict[str, Any] = {"replicas": 1}
    for name, value in flat.items():
        if name == "replicas":
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise SceneError(f"{src}: sweep.replicas = {_show(value)} must be an integer >= 1")
            out["replicas"] = value
            continue
        sec, key, spec = _sweep_axis_spec(name, src)
        if isinstance(value, dict):
            values = _sweep_range(name, value, spec, src)
        elif isinstance(value, list):
            if not value:
                raise SceneError(f"{src}: sweep '{name}' = [] is empty; give at least one value")
            values = value
        else:
            raise SceneError(f"{src}: sweep '{name}' = {_show(value)} is {_typename(value)}; expected a list of values "
                             f"or a range table {{start = a, stop = b, num = n}}")
        checked = [_check_value(sec, key, v, spec, f"{src} [sweep]") for v in values]
        seen = set()
        for v in checked:
            if v in seen:
                raise SceneError(f"{src}: sweep '{name}' lists {_show(v)} twice; each value of an axis must be distinct")
            seen.add(v)
        out[name] = checked
    return out


def _cross_checks(s: dict, src: str) -> None:
    c = s["checks"]
    if not c["phi_min"] < c["phi_max"]:
        raise SceneError(f"{src}: checks.phi_min = {c['phi_min']!r} must be below checks.phi_max = {c['phi_max']!r}")
    p = s["cells"]["patch"]
    lmin = min(s["lattice"]["Lx"], s["lattice"]["Ly"])
    if p > lmin:
        raise SceneError(f"{src}: cells.patch = {p} is larger than the lattice (min(Lx, Ly) = {lmin}); expected 0 or an odd integer <= {lmin}")
    grow = s["cells"]["patch_max"]
    if grow > lmin or 0 < grow < p:
        raise SceneError(f"{src}: cells.patch_max = {grow} must lie between cells.patch ({p}) and the lattice's "
                         f"shorter side ({lmin}), or be 0")


def _parse_text(text: str, source: str) -> dict:
    if not text.strip():
        raise SceneError(f"{source}: the scene file is empty; expected TOML sections such as [lattice] or preset = \"name\"")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        msg = " ".join(str(e).split())
        raise SceneError(f"{source}: invalid TOML: {msg}") from None


def loads_scene(text: str, source: str = "scene") -> dict:
    """Parse and validate scene text (TOML)."""
    return validate_scene(_parse_text(text, source), source)


def load_scene(path: str | os.PathLike) -> dict:
    """Read, validate and default a scene file."""
    p = os.fspath(path)
    src = os.path.basename(p) or p
    if not os.path.exists(p):
        raise SceneError(f"{p}: scene file not found")
    if os.path.isdir(p):
        raise SceneError(f"{p}: is a directory; expected a scene file (.toml)")
    try:
        with open(p, "rb") as f:
            data = f.read(_MAX_SCENE_BYTES + 1)
    except OSError as e:
        raise SceneError(f"{p}: cannot read scene file: {e.strerror or e}") from None
    if len(data) > _MAX_SCENE_BYTES:
        raise SceneError(f"{p}: scene file is larger than 1 MiB; not a scene file")
    if b"\x00" in data:
        raise SceneError(f"{p}: binary data (NUL bytes); expected a TOML text file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise SceneError(f"{p}: not UTF-8 text (bad byte at offset {e.start}); expected a TOML text file") from None
    return validate_scene(_parse_text(text, src), src)


def _parse_literal(text: str, spec: Key | None) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        # Bare words are accepted for string keys: --set run.device=cuda:1
        if spec is not None and spec.type == "str" and text and "\n" not in text:
            return text
        raise


def apply_overrides(scene: dict, overrides: list[str] | tuple[str, ...]) -> dict:
    """Apply ``section.key=value`` overrides (values are TOML literals) and re-validate.

    Returns a new scene; ``scene`` is not modified. Bare words are accepted for string keys
    (``run.device=cuda:1``).
    """
    raw = copy.deepcopy(scene)
    for item in overrides:
        src = f"--set {item}"
        if not isinstance(item, str) or "=" not in item:
            raise SceneError(f"{src}: expected section.key=value, e.g. model.zeta=0.02")
        name, text = item.split("=", 1)
        name, text = name.strip(), text.strip()
        if name.split(".", 1)[0] == SWEEP_SECTION:
            # --set sweep.replicas=3, --set 'sweep.model.zeta=[0.01, 0.02]', --set 'sweep.model.zeta={start=0, stop=1, num=3}'
            sub = name.split(".", 1)[1] if "." in name else ""
            if not sub or not text:
                raise SceneError(f"{src}: expected sweep.replicas=N or sweep.section.key=[values], e.g. sweep.model.zeta=[0.01, 0.02]")
            try:
                value = tomllib.loads(f"v = {text}")["v"]
            except tomllib.TOMLDecodeError:
                raise SceneError(f"{src}: value {text!r} for sweep.{sub} is not a TOML literal; expected a list or a range table") from None
            sweep = dict(raw.get(SWEEP_SECTION) or {})
            sweep[sub] = value
            raw[SWEEP_SECTION] = sweep
            continue
        if name.count(".") != 1:
            owner = _where_else(name)
            hint = f"; did you mean '{owner}.{name}'?" if owner and "." not in owner else _suggest(name, _all_keys())
            raise SceneError(f"{src}: key '{name}' must be section.key{hint}")
        sec, key = name.split(".")
        if sec not in SCHEMA:
            raise SceneError(f"{src}: unknown section '{sec}'{_suggest(sec, SCHEMA)}; sections are {', '.join(SCHEMA)}")
        spec = SCHEMA[sec].get(key)
        if spec is None:
            hint = _suggest(key, SCHEMA[sec])
            if not hint:
                owner = _where_else(key, exclude=sec)
                hint = f"; did you mean '{owner}.{key}'?" if owner and "." not in owner else f"; keys of [{sec}] are {', '.join(SCHEMA[sec])}"
            raise SceneError(f"{src}: unknown key '{sec}.{key}'{hint}")
        if not text:
            raise SceneError(f"{src}: no value for {sec}.{key}; expected {spec.allowed}")
        try:
            value = _parse_literal(text, spec)
        except tomllib.TOMLDecodeError:
            raise SceneError(f"{src}: value {text!r} for {sec}.{key} is not a TOML literal; expected {spec.allowed}") from None
        raw.setdefault(sec, {})[key] = value
    return validate_scene(raw, "--set")


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        r = repr(v)
        return r if any(c in r for c in ".en") else r + ".0"
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=True)
    raise TypeError(f"cannot write {type(v).__name__} to a scene file")


def scene_to_toml(scene: dict) -> str:
    """Write a (validated) scene as TOML; ``loads_scene(scene_to_toml(s)) == s``."""
    scene = validate_scene(scene, "scene")
    lines = ["# warpcell scene (every key written; see docs/FORMAT.md)"]
    for sec, keys in SCHEMA.items():
        lines.append("")
        lines.append(f"[{sec}]")
        for k in keys:
            lines.append(f"{k} = {_toml_value(scene[sec][k])}")
    sweep = scene.get(SWEEP_SECTION)
    if sweep is not None:
        lines += ["", f"[{SWEEP_SECTION}]"]
        for name, value in sweep.items():
            if name == "replicas":
                lines.append(f"replicas = {value}")
            else:
                lines.append(f"{json.dumps(name)} = [{', '.join(_toml_value(v) for v in value)}]")
    return "\n".join(lines) + "\n"


def list_presets() -> list[str]:
    """Names of the shipped presets (``warpcell/scenes/*.toml``), sorted."""
    root = resources.files("warpcell.scenes")
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def _load_preset_raw(name: str, source: str = "preset") -> dict:
    names = list_presets()
    if name not in names:
        raise SceneError(f"{source}: unknown preset {_show(name)}{_suggest(name, names)}; presets are {', '.join(names)}")
    text = resources.files("warpcell.scenes").joinpath(f"{name}.toml").read_text(encoding="utf-8")
    raw = _parse_text(text, f"preset {name}")
    if "preset" in raw:
        raise SceneError(f"preset {name}: a preset file cannot itself name a preset")
    return raw


def load_preset(name: str) -> dict:
    """The validated, fully-defaulted scene of a shipped preset."""
    return validate_scene(_load_preset_raw(name), f"preset {name}", _allow_preset=False)
