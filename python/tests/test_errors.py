"""Bad input raises ConfigError (a ValueError) with the command line's
message and never crashes the interpreter: the scenario cases of the CLI's
bad-input catalogue are fed through the package, as files, as TOML text and
as dicts."""

import ast
import math
import re
import subprocess
import sys

import pytest

import dtfel

from conftest import REPO

CATALOGUE = REPO / "crates" / "dtfel-cli" / "tests" / "all" / "bad_input_catalogue.rs"

GOOD = {
    "name": "base",
    "steps": 20,
    "plant": {"order": 1, "known": "-0.5*x1", "basis": ["sin(u1)"], "theta": [0.1], "initial": [0.0]},
    "reference": {"kind": "sine", "amplitude": 1.0, "period": 100},
    "disturbance": {"kind": "pulse", "amplitude": 0.5, "start": 4, "end": 8},
    "controller": {"law": "composite", "gains": [0.8, 1.0], "d": "paper", "gamma": 0.1},
}


def edited(**changes):
    import copy

    d = copy.deepcopy(GOOD)
    for path, v in changes.items():
        sec, key = path.split("__")
        d[sec][key] = v
    return d


def test_a_bad_scenario_dict_names_the_field():
    assert dtfel.simulate(GOOD).outcome == "completed"
    with pytest.raises(dtfel.ConfigError, match=r"controller\.gamma"):
        dtfel.simulate(edited(controller__gamma="big"))
    with pytest.raises(dtfel.ConfigError, match=r"plant.*colour"):
        dtfel.simulate(edited(plant__colour="red"))
    with pytest.raises(dtfel.ConfigError, match=r"controller\.law"):
        dtfel.simulate(edited(controller__law="telepathy"))
    with pytest.raises(ValueError):  # ConfigError is a ValueError
        dtfel.simulate(edited(plant__theta=[0.1, 0.2]))
    with pytest.raises(dtfel.ConfigError, match=r"scenario: plant\.theta\[0\]"):
        dtfel.simulate(edited(plant__theta=[object()]))


def test_a_config_error_carries_the_field_path():
    with pytest.raises(dtfel.ConfigError, match=r"controller\.gamma") as e:
        dtfel.simulate(edited(controller__gamma=-1.0))
    assert e.value.path == ("controller", "gamma")
    with pytest.raises(dtfel.ConfigError, match=r"plant\.basis\[1\]") as e:
        dtfel.simulate(edited(plant__basis=["sin(u1)", "nosuch(x1)"], plant__theta=[0.1, 0.2]))
    assert e.value.path == ("plant", "basis", 1)
    # An error raised in Python names no field path.
    with pytest.raises(dtfel.ConfigError, match="give num and den") as e:
        dtfel.spr(object())
    assert e.value.path is None


def test_non_finite_coefficients_raise():
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(dtfel.ConfigError, match="num"):
            dtfel.spr([1.0, bad], [1.0, 0.5])
        with pytest.raises(dtfel.ConfigError, match="den"):
            dtfel.spr([1.0], [1.0, bad])
        with pytest.raises(dtfel.ConfigError, match="gains"):
            dtfel.gains([0.8, bad])
        with pytest.raises(dtfel.ConfigError, match="kp"):
            dtfel.regions([0.1, bad], [0.2])
        with pytest.raises(dtfel.ConfigError, match=r"plant\.theta"):
            dtfel.simulate(edited(plant__theta=[bad]))
    with pytest.raises(dtfel.ConfigError, match="num"):
        dtfel.spr([], [1.0])
    with pytest.raises(dtfel.ConfigError):
        dtfel.spr([1.0, 2.0, 3.0], [1.0, 0.5])
    with pytest.raises(dtfel.ConfigError):
        dtfel.spr(["x"], [1.0])


def test_bad_arguments_raise_config_error():
    with pytest.raises(dtfel.ConfigError, match="d"):
        dtfel.gains([0.8, 1.0], d="sometimes")
    with pytest.raises(dtfel.ConfigError, match="require"):
        dtfel.design(2, require="magic")
    with pytest.raises(dtfel.ConfigError, match="taps"):
        dtfel.design(0)
    with pytest.raises(dtfel.ConfigError, match="kp"):
        dtfel.sweep(GOOD, "0:1", "0:1:3")
    with pytest.raises(dtfel.ConfigError, match="controller.gains"):
        dtfel.sweep(edited(controller__gains=[0.5]), "0:1:2", "0:1:2")
    with pytest.raises(dtfel.ConfigError, match="plant.thetaa"):
        dtfel.study(GOOD, {"plant.thetaa[0]": "0:1:3"})
    with pytest.raises(dtfel.ConfigError, match="samples"):
        dtfel.study(GOOD, {"controller.gamma": "U(0,1)"})
    with pytest.raises(dtfel.ConfigError, match="no effect"):
        dtfel.study(GOOD, {"output.every": "1:3:3"})
    with pytest.raises(dtfel.ConfigError):
        dtfel.simulate(42)
    with pytest.raises(dtfel.ConfigError, match="cannot read"):
        dtfel.simulate("no-such-file.toml")


def rust_string(lit):
    """A Rust string literal ("..." with escapes) as Python text."""
    return ast.literal_eval(lit)


def catalogue_base():
    src = CATALOGUE.read_text()
    m = re.search(r'const BASE: &str = r#"(.*?)"#;', src, re.S)
    return src, m.group(1)


STR = r'"(?:[^"\\]|\\.)*"'


def catalogue_scenarios():
    """The catalogue's scenario cases written with plain literals:
    edited(name, old, new, ..) and appended(name, extra, ..)."""
    src, base = catalogue_base()
    cases = []
    for m in re.finditer(rf"edited\(\s*({STR}),\s*({STR}),\s*({STR}),", src):
        name, old, new = map(rust_string, m.groups())
        if old in base:
            cases.append((name, base.replace(old, new, 1)))
    for m in re.finditer(rf"appended\(\s*({STR}),\s*({STR}),", src):
        name, extra = map(rust_string, m.groups())
        cases.append((name, f"{base}{extra}\n"))
    return cases


CASES = catalogue_scenarios()

# Cases whose limit is about the output file: the Python API writes none.
IN_MEMORY_INSTEAD_OF_DISK = {"trace larger than the free space"}


def test_the_catalogue_was_read():
    assert len(CASES) >= 30, len(CASES)


@pytest.mark.parametrize("name,text", CASES, ids=[c[0] for c in CASES])
def test_catalogue_case_raises_the_clis_message(name, text, cli, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    r = cli("simulate", f, "--out", tmp_path / "out", check=False)
    assert r.returncode == 2, (name, r.stderr)
    with pytest.raises(dtfel.ConfigError) as e:
        dtfel.simulate(f)
    if name in IN_MEMORY_INSTEAD_OF_DISK:
        # The CLI checks the disk it streams to; Python keeps the trace in
        # memory and checks that instead, naming the same field.
        assert "steps" in str(e.value) and "memory" in str(e.value), str(e.value)
    else:
        assert r.stderr.strip() == f"dtfel: error: {e.value}", name
    # As text and (where TOML reads it) as a dict: refused, never a crash.
    with pytest.raises(dtfel.ConfigError):
        dtfel.simulate(text)
    try:
        import tomllib

        d = tomllib.loads(text)
    except Exception:
        return
    with pytest.raises(dtfel.ConfigError):
        dtfel.simulate(d)


def test_hostile_inputs_never_crash_the_interpreter():
    # Each in a child interpreter: a crash (abort, segfault) shows as a signal.
    code = r'''
import dtfel, math
bad = [
    lambda: dtfel.spr([1.0] * 1000, [1.0] * 1000),
    lambda: dtfel.spr([1e308, 1e308], [1e-308, 1e308]),
    lambda: dtfel.spr([0.0], [0.0]),
    lambda: dtfel.gains([0.1] * 20000),
    lambda: dtfel.simulate({"steps": 10**19}),
    lambda: dtfel.simulate({"steps": 10, "plant": {"order": 1, "known": "(" * 5000 + "x1" + ")" * 5000}, "controller": {"law": "fel", "gains": [1.0]}}),
    lambda: dtfel.simulate({"steps": 10, "plant": {"order": 10**9}, "controller": {"law": "fel", "gains": [1.0]}}),
    lambda: dtfel.simulate({"steps": 5, "plant": {"order": 1, "theta": [[[[[1]]]]]}, "controller": {"law": "fel", "gains": [1.0]}}),
    lambda: dtfel.simulate({1: 2}),
    lambda: dtfel.regions([], []),
    lambda: dtfel.study({"steps": 1}, {"x": "1:2:3"}),
    lambda: dtfel.study({"steps": 10, "plant": {"order": 1}, "controller": {"law": "fel", "gains": [1.0]}}, {"plant.order": "1:10**9:3"}),
]
for f in bad:
    try:
        f()
    except (ValueError, RuntimeError, TypeError, OverflowError):
        pass
print("survived")
'''
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "survived" in r.stdout, r.stderr[-2000:]
