"""The package equals the command line bit for bit: simulate (summary and
trace) on every shipped scenario, spr on 1000 random discrete systems,
regions, sweep and study."""

import csv
import json
import math
import struct

import numpy as np
import pytest

import dtfel

from conftest import ALL_SCENARIOS, GENERAL_SCENARIOS, REPO, SCENARIOS


def bits(x):
    return struct.pack("<d", x)


def same_float_column(ours, cells):
    """Bit-for-bit: an empty cell is NaN; any other cell parses to the same bits."""
    assert len(ours) == len(cells)
    for i, (a, c) in enumerate(zip(ours, cells)):
        if c == "":
            assert math.isnan(a), (i, a)
        else:
            assert bits(float(a)) == bits(float(c)), (i, a, c)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    return {h: [r[j] for r in body] for j, h in enumerate(head)}, head


@pytest.mark.parametrize("path", ALL_SCENARIOS, ids=lambda p: p.stem)
def test_simulate_equals_the_cli_on_every_shipped_scenario(path, cli, tmp_path):
    cli("simulate", path, "--out", tmp_path / "o", "--json")
    theirs = json.loads((tmp_path / "o" / "summary.json").read_text())
    run = dtfel.simulate(path)
    assert run.summary == theirs
    # Floats in the summary: the same bits.
    for k, v in theirs.items():
        if isinstance(v, float):
            assert bits(v) == bits(run.summary[k]), k
    cols, head = read_csv(tmp_path / "o" / "trace.csv")
    assert list(run.trace) == head
    assert [int(c) for c in cols["k"]] == run.trace["k"].tolist()
    for h in head[1:]:
        same_float_column(run.trace[h].tolist(), cols[h])
    assert run.outcome == theirs["outcome"]



def test_a_run_diverged_at_its_first_step_has_the_clis_null_statistics(cli, tmp_path):
    """A one-channel run that diverged at k = 0 gave rms_error 0 in Python
    (a claim of perfect tracking) where the CLI's summary.json says null."""
    text = (REPO / "scenarios" / "s1.toml").read_text()
    for old, new in [
        ('kind = "sine"\namplitude = 1.0\nperiod = 100', 'kind = "constant"\nvalue = 1000'),
        ("gains = [0.8, 1.0]", "gains = [1e306, 1e306]"),
        ('d = "paper"', "d = 1.0"),
    ]:
        assert old in text, old
        text = text.replace(old, new)
    (tmp_path / "d0.toml").write_text(text)
    cli("simulate", tmp_path / "d0.toml", "--out", tmp_path / "o", "--json")
    theirs = json.loads((tmp_path / "o" / "summary.json").read_text())
    run = dtfel.simulate(text)
    assert theirs["steps"] == 0 and theirs["rms_error"] is None, theirs
    assert run.summary == theirs
    assert run.summary["max_abs_error"] is None

def test_the_parity_test_covers_both_plant_families():
    # Guards the parametrisation above: a glob or filter that lost the
    # general plants (arm, cart-pole, MIMO) would make the parity vacuous for them.
    assert len(GENERAL_SCENARIOS) >= 3 and len(SCENARIOS) >= 3
    assert set(GENERAL_SCENARIOS) | set(SCENARIOS) == set(ALL_SCENARIOS)


@pytest.mark.parametrize(
    "path",
    [p for p in ALL_SCENARIOS if p.stem in ("augmented-fel", "two-link-arm", "mimo-discrete", "cart-pole-open-loop")],
    ids=lambda p: p.stem,
)
def test_simulate_takes_text_dicts_and_paths_alike(path):
    import tomllib

    text = path.read_text()
    a = dtfel.simulate(path)
    b = dtfel.simulate(text)
    c = dtfel.simulate(tomllib.loads(text)) if "file" not in text else b
    for r in (b, c):
        assert r.summary == a.summary
        assert list(r.trace) == list(a.trace)
        for k in a.trace:
            assert np.array_equal(r.trace[k], a.trace[k], equal_nan=True)


@pytest.mark.parametrize("path", GENERAL_SCENARIOS, ids=lambda p: p.stem)
def test_a_bad_general_scenario_dict_names_the_field(path):
    import tomllib

    d = tomllib.loads(path.read_text())
    d["plant"]["no_such_field"] = 1
    with pytest.raises(dtfel.ConfigError, match="no_such_field"):
        dtfel.simulate(d)
    d = tomllib.loads(path.read_text())
    d["steps"] = 0
    with pytest.raises(dtfel.ConfigError, match="steps"):
        dtfel.simulate(d)


def random_system(rng):
    """A random discrete H(z) = N/D: degree 1..4, poles inside or near the unit
    circle, some lightly damped, some unstable."""
    n = int(rng.integers(1, 5))
    poles = []
    while len(poles) < n:
        if n - len(poles) >= 2 and rng.random() < 0.6:
            r = rng.uniform(0.3, 1.05)
            th = rng.uniform(0.05, math.pi - 0.05)
            poles += [r * np.exp(1j * th), r * np.exp(-1j * th)]
        else:
            poles.append(rng.uniform(-1.05, 1.05))
    den = np.real(np.poly(poles))
    if rng.random() < 0.4:
        # Near H = a: a den plus a perturbation (many PR/SPR, some just not).
        num = rng.uniform(0.2, 2.0) * den + rng.normal(scale=rng.uniform(0.01, 0.5), size=n + 1)
    else:
        num = rng.normal(size=int(rng.integers(1, n + 2)))
    return [round(float(x), 6) for x in num], [round(float(x), 6) for x in den]


SPR_SYSTEMS = 1000


def test_spr_on_1000_random_systems_equals_the_cli(cli):
    rng = np.random.default_rng(20071)
    counts = {"spr": 0, "pr": 0, "unstable": 0}
    for _ in range(SPR_SYSTEMS):
        num, den = random_system(rng)
        r = cli("spr", "--num", " ".join(map(repr, num)), "--den", " ".join(map(repr, den)), "--json", check=False)
        ours = None
        try:
            ours = dtfel.spr(num, den).to_dict()
        except (dtfel.ConfigError, RuntimeError) as e:
            assert r.returncode != 0, (num, den, str(e))
            continue
        assert r.returncode == 0, (num, den, r.stderr)
        assert ours == json.loads(r.stdout), (num, den)
        counts["spr"] += ours["strictly_positive_real"]
        counts["pr"] += ours["positive_real"]
        counts["unstable"] += not ours["stable"]
    # The sample covers every kind of verdict.
    assert counts["spr"] > 150 and counts["unstable"] > 50, counts
    assert counts["pr"] < SPR_SYSTEMS - counts["unstable"], counts


def test_spr_takes_python_control_systems():
    control = pytest.importorskip("control")
    sys = control.tf([1.0, 0.2], [1.0, -0.5], True)
    assert dtfel.spr(sys).to_dict() == dtfel.spr([1.0, 0.2], [1.0, -0.5]).to_dict()
    v = dtfel.spr(sys)
    assert isinstance(v.certificate.p, np.ndarray)
    with pytest.raises(dtfel.ConfigError, match="continuous"):
        dtfel.spr(control.tf([1.0], [1.0, 1.0]))


def test_regions_equal_the_cli_grid(cli, tmp_path):
    cli("gains", "--kp", "-1.2:1.2:31", "--kd", "-2.5:2.5:23", "--d", "paper", "--out", tmp_path / "g")
    cols, _ = read_csv(tmp_path / "g" / "regions.csv")
    kp = sorted({float(x) for x in cols["kp"]})
    kd = sorted({float(x) for x in cols["kd"]})
    r = dtfel.regions(kp, kd, d="paper")
    assert r["schur"].shape == (len(kd), len(kp))
    for name in ("schur", "paper", "pr", "spr"):
        theirs = np.array([c in ("1", "true") for c in cols[name]]).reshape(len(kd), len(kp))
        # regions.csv is row-major over kd, kp: the same indexing.
        assert np.array_equal(r[name], theirs), name
    assert r["pr"].any() and not r["pr"].all()


def test_sweep_equals_the_cli(cli, tmp_path):
    s1 = [p for p in SCENARIOS if p.stem == "s1"][0]
    cli("sweep", s1, "--kp", "-1:2:9", "--kd", "-1:2:7", "--out", tmp_path / "w")
    cols, head = read_csv(tmp_path / "w" / "map.csv")
    ours = dtfel.sweep(s1, "-1:2:9", (-1, 2, 7))
    assert list(ours) == head
    assert list(ours["outcome"]) == cols["outcome"]
    for h in ("kp", "kd", "rms_tail", "diverged_at"):
        same_float_column(ours[h].tolist(), cols[h])


@pytest.mark.parametrize(
    "vary,extra",
    [
        ({"plant.theta[0]": "0.05:0.6:4", "controller.gains[1]": "0.2:2.2:5"}, {}),
        ({"controller.gamma": "U(0.01,2)", "disturbance.amplitude": "N(0.5,0.5)"}, {"samples": 37, "seed": 4}),
    ],
    ids=["grid", "samples"],
)
def test_study_equals_the_cli(vary, extra, cli, tmp_path):
    s1 = [p for p in SCENARIOS if p.stem == "s1"][0]
    args = ["study", s1]
    for k, v in vary.items():
        sep = "~" if "(" in v else "="
        args += ["--vary", f"{k}{sep}{v}"]
    if extra:
        args += ["--samples", extra["samples"], "--seed", extra["seed"]]
    cli(*args, "--out", tmp_path / "s")
    cols, head = read_csv(tmp_path / "s" / "study.csv")
    ours = dtfel.study(s1, vary, **extra)
    assert list(ours) == head
    assert list(ours["outcome"]) == cols["outcome"]
    for h in head:
        if h != "outcome":
            same_float_column(ours[h].tolist(), cols[h])


def test_a_csv_reference_is_read_as_the_cli_reads_it(cli, tmp_path, monkeypatch):
    s1 = [p for p in SCENARIOS if p.stem == "s1"][0].read_text()
    start = s1.index("[reference]")
    end = s1.index("[disturbance]")
    text = s1[:start] + '[reference]\nkind = "csv"\nfile = "ref.csv"\ncolumn = "xd"\n\n' + s1[end:]
    rows = "\n".join(f"{k},{math.sin(k / 7.0)!r}" for k in range(1002))
    (tmp_path / "ref.csv").write_text("k,xd\n" + rows + "\n")
    f = tmp_path / "csvref.toml"
    f.write_text(text)
    cli("simulate", f, "--out", tmp_path / "o", "--json")
    theirs = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert dtfel.simulate(f).summary == theirs
    # TOML text and dicts: relative to the working directory.
    monkeypatch.chdir(tmp_path)
    assert dtfel.simulate(text).summary == theirs
    monkeypatch.chdir(tmp_path / "o")
    with pytest.raises(dtfel.ConfigError, match="reference.file"):
        dtfel.simulate(text)


@pytest.mark.parametrize(
    "args,call",
    [
        (("gains", "--gains", "0.8 1.0", "--d", "paper"), lambda: dtfel.gains([0.8, 1.0], d="paper")),
        (("gains", "--gains", "-0.3 0.2 1.1", "--d", "spr"), lambda: dtfel.gains([-0.3, 0.2, 1.1], d="spr")),
        (("design", "--taps", "2", "--d", "spr", "--require", "spr"), lambda: dtfel.design(2, d="spr", require="spr")),
        (("design", "--taps", "2", "--d", "0.5", "--require", "pr"), lambda: dtfel.design(2, d=0.5, require="pr")),
    ],
    ids=["gains-paper", "gains-spr-3", "design-spr", "design-pr-fixed-d"],
)
def test_gains_and_design_equal_the_cli(args, call, cli):
    theirs = json.loads(cli(*args, "--json").stdout)
    ours = call()
    if ours.get("certificate"):
        ours["certificate"]["p"] = ours["certificate"]["p"].tolist()
    # Every field, in the CLI's order (design's margin_kind and margin_covers too).
    assert list(ours) == list(theirs)
    assert ours == theirs
