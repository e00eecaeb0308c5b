"""Sweeps and studies of every scenario kind the command line sweeps and
studies (normal form with several channels, `discrete` and `continuous`
plants) equal the command line's map.csv / study.csv bit for bit, and
`channel=` is required and refused exactly where `--channel` is."""

import pathlib

import numpy as np
import pytest

import dtfel

from conftest import ALL_SCENARIOS
from test_parity import read_csv, same_float_column


def shipped(stem):
    return [p for p in ALL_SCENARIOS if p.stem == stem][0]


def discrete_two_taps(tmp_path):
    """The shipped two-channel `discrete` plant with two taps per channel
    (its file has one) and fewer steps: a plant a sweep can take."""
    text = shipped("mimo-discrete").read_text()
    text = text.replace("steps = 2000", "steps = 400", 1)
    text = text.replace("gains = [[0.5], [0.5]]", "gains = [[0.1, 0.5], [0.1, 0.5]]", 1)
    assert "[[0.1, 0.5], [0.1, 0.5]]" in text and "steps = 400" in text
    f = tmp_path / "mimo-discrete-2taps.toml"
    f.write_text(text)
    return f


def same_columns(ours, cols, head):
    assert list(ours) == head
    assert list(ours["outcome"]) == cols["outcome"]
    for h in head:
        if h != "outcome":
            same_float_column(ours[h].tolist(), cols[h])


@pytest.mark.parametrize("channel", [1, 2])
def test_sweep_of_a_two_channel_normal_form_equals_the_cli(channel, cli, tmp_path):
    f = shipped("mimo-normal-form")
    cli("sweep", f, "--kp", "-0.5:1.5:5", "--kd", "0:2:4", "--channel", channel, "--out", tmp_path / "w")
    cols, head = read_csv(tmp_path / "w" / "map.csv")
    ours = dtfel.sweep(f, "-0.5:1.5:5", (0, 2, 4), channel=channel)
    same_columns(ours, cols, head)
    # The grid reaches more than one outcome: the parity is not of a constant.
    assert len(set(ours["outcome"])) > 1, ours["outcome"]


def test_sweep_of_a_discrete_plant_equals_the_cli(cli, tmp_path):
    f = discrete_two_taps(tmp_path)
    cli("sweep", f, "--kp", "-0.4:0.4:3", "--kd", "0:1.5:4", "--channel", "2", "--out", tmp_path / "w")
    cols, head = read_csv(tmp_path / "w" / "map.csv")
    # TOML text and a dict give the same as the path.
    import tomllib

    for scenario in (f, f.read_text(), tomllib.loads(f.read_text())):
        ours = dtfel.sweep(scenario, "-0.4:0.4:3", "0:1.5:4", channel=2)
        same_columns(ours, cols, head)
    assert np.isfinite(ours["rms_tail"]).any()


@pytest.mark.parametrize(
    "stem,vary,extra",
    [
        ("mimo-normal-form", {"controller.gains[1][0]": "0:1:3", "plant.theta[1]": "0.1:0.3:2"}, {}),
        ("mimo-normal-form", {"controller.gamma": "U(0.01,0.5)"}, {"samples": 9, "seed": 3}),
        ("mimo-discrete", {"plant.params.th1": "0.2:0.8:3", "controller.gamma": "0.02:0.1:2"}, {}),
        ("mimo-discrete", {"disturbance[0].amplitude": "N(0.1,0.05)"}, {"samples": 5, "seed": 1}),
    ],
    ids=["normal-form-grid", "normal-form-samples", "discrete-grid", "discrete-samples"],
)
def test_study_of_scenarios_with_channels_equals_the_cli(stem, vary, extra, cli, tmp_path):
    f = shipped(stem)
    text = f.read_text()
    if "disturbance" in "".join(vary) and "[[disturbance]]" not in text:
        # A disturbance to vary: a pulse on channel 1's input.
        text += '\n[[disturbance]]\nkind = "pulse"\namplitude = 0.1\nstart = 500\nend = 600\n\n[[disturbance]]\nkind = "none"\n'
    text = text.replace("steps = 2000", "steps = 600", 1)
    g = tmp_path / f.name
    g.write_text(text)
    args = ["study", g]
    for k, v in vary.items():
        args += ["--vary", f"{k}{'~' if '(' in v else '='}{v}"]
    if extra:
        args += ["--samples", extra["samples"], "--seed", extra["seed"]]
    cli(*args, "--out", tmp_path / "s")
    cols, head = read_csv(tmp_path / "s" / "study.csv")
    ours = dtfel.study(g, vary, **extra)
    same_columns(ours, cols, head)
    assert any(h.startswith("theta_hat_") for h in head)


def test_dask_study_of_a_scenario_with_channels_equals_the_study():
    distributed = pytest.importorskip("distributed")
    import dtfel.dask

    text = shipped("mimo-discrete").read_text().replace("steps = 2000", "steps = 300", 1)
    vary = {"plant.params.th2": "U(0.1,0.5)"}
    one = dtfel.study(text, vary, samples=7, seed=2)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        two = dtfel.dask.study(text, vary, samples=7, seed=2, client=client, shards=3)
    assert list(two) == list(one)
    for k in one:
        if k == "outcome":
            assert list(two[k]) == list(one[k])
        else:
            assert np.array_equal(two[k], one[k], equal_nan=True), k


def cli_error(cli, *args):
    r = cli(*args, check=False)
    assert r.returncode == 2, r.stderr
    (line,) = r.stderr.strip().splitlines()
    return line


@pytest.mark.parametrize(
    "stem,channel,needle",
    [
        ("s1", 1, "one channel"),
        ("mimo-normal-form", None, "2 channels"),
        ("mimo-normal-form", 0, "1..2"),
        ("mimo-normal-form", 3, "1..2"),
        ("two-link-arm", None, "2 channels"),
    ],
)
def test_channel_is_required_and_refused_as_the_cli_does(stem, channel, needle, cli, tmp_path):
    f = shipped(stem)
    extra = [] if channel is None else ["--channel", channel]
    line = cli_error(cli, "sweep", f, "--kp", "0:1:2", "--kd", "0:1:2", *extra, "--out", tmp_path / "o")
    with pytest.raises(dtfel.ConfigError) as e:
        dtfel.sweep(f, "0:1:2", "0:1:2", channel=channel)
    msg = str(e.value)
    assert msg.startswith("channel: ") and needle in msg, msg
    assert e.value.path == ("channel",)
    # The command line's text, with its flag's name for the argument's, and
    # the file it picks a channel of after the flag.
    flagged = msg.replace("channel: ", f"--channel: {f}: ", 1).replace("; channel picks", "; --channel picks")
    assert flagged.replace("(channel ", "(--channel ") in line, (msg, line)


def test_a_channel_without_two_taps_is_refused_naming_its_gains(cli):
    f = shipped("mimo-discrete")
    line = cli_error(cli, "sweep", f, "--kp", "0:1:2", "--kd", "0:1:2", "--channel", "2")
    with pytest.raises(dtfel.ConfigError) as e:
        dtfel.sweep(f, "0:1:2", "0:1:2", channel=2)
    msg = str(e.value)
    assert "controller.gains[1]: a sweep needs exactly two taps" in msg and "channel 2 has 1" in msg, msg
    assert msg in line, (msg, line)
    assert e.value.path == ("controller", "gains", 1)


@pytest.mark.parametrize("bad", [-1, 1.5, "1", True])
def test_a_channel_that_is_not_a_channel_number_is_refused(bad):
    with pytest.raises(dtfel.ConfigError, match="^channel: "):
        dtfel.sweep(shipped("mimo-normal-form"), "0:1:2", "0:1:2", channel=bad)
