"""relief.load_protocol, Protocol.trial_list, relief.simulate and
relief.generate_stimuli against `relief protocol check`, `relief
simulate` and `relief stimuli`."""

import os

import numpy as np
import pytest

import relief

MODEL = ("psychometric:family=weibull,kappa=0.05,k=1,beta=3,lapse=0.02,"
         "seed=7,realtime=false")


@pytest.fixture(scope="module")
def protocol_path(source_dir):
    return os.path.join(source_dir, "protocols", "roughness-2afc.toml")


def test_load_protocol(cli, protocol_path):
    p = relief.load_protocol(protocol_path)
    assert p.task == "roughness2afc" and p.design == "constant"
    out = cli.ok("protocol", "check", protocol_path)
    assert f"{len(p.conditions)} conditions" in out
    c = p.conditions[0]
    assert set(c) == {"condition", "object", "texture", "theta_deg", "phi_deg",
                      "s", "test_mode", "reference_mode"}
    assert [c["condition"] for c in p.conditions] == list(range(1, len(p.conditions) + 1))
    assert p.settings["experiment"]["seed"] == 20070801
    assert sorted(p.settings["factors"]["theta_deg"]) == sorted(
        {c["theta_deg"] for c in p.conditions})
    assert p.staircases == []
    assert len(p.sha256) == 64 and p.text.startswith("#")


def test_trial_list_equals_the_simulated_session(protocol_path, tmp_path):
    p = relief.load_protocol(protocol_path)
    trials = p.trial_list("sim01", session=1)
    assert len(trials) > 0 and trials[0]["slot"] == 1
    assert {t["test_side"] for t in trials} <= {"left", "right"}
    rows = relief.simulate(p, MODEL, observers=1, data=tmp_path / "data")
    with open(rows[0].trial_list) as f:
        assert f.read() == p.trial_list_tsv("sim01", 1)
    # Another observer or session gets another order.
    assert p.trial_list("sim02") != trials
    with pytest.raises(relief.InputError, match="BIDS label"):
        p.trial_list("sim_01")


def test_bad_protocol_lists_every_problem(cli, tmp_path, protocol_path):
    bad = tmp_path / "bad.toml"
    text = open(protocol_path).read()
    bad.write_text(text.replace("seed = 20070801", "seed = -3\nunknown_key = 1"))
    expected = cli.error("protocol", "check", bad)
    with pytest.raises(relief.ProtocolError) as e:
        relief.load_protocol(bad)
    assert isinstance(e.value, relief.InputError)
    assert e.value.diagnostics == expected and len(expected) >= 2
    assert str(e.value).splitlines() == expected
    with pytest.raises(relief.ProtocolError, match="missing.toml"):
        relief.load_protocol(tmp_path / "missing.toml")


def test_simulate_equals_cli(cli, protocol_path, tmp_path):
    cli.ok("simulate", protocol_path, "--model", MODEL, "--observers", "1",
           "--data", tmp_path / "cli", "--quiet")
    rows = relief.simulate(protocol_path, MODEL, observers=1, data=tmp_path / "py")
    assert [r.observer for r in rows] == ["sim01"]
    for r in rows:
        assert r.completed and not r.skipped and r.session == 1
        cli_log = r.log.replace(str(tmp_path / "py"), str(tmp_path / "cli"))
        assert open(r.log).read() == open(cli_log).read()
    # resume skips finished sessions; bad input raises.
    again = relief.simulate(protocol_path, MODEL, observers=1,
                            data=tmp_path / "py", resume=True)
    assert all(r.skipped for r in again)
    expected = cli.error("simulate", protocol_path, "--model", "nosuch:x=1",
                         "--data", tmp_path / "z")
    with pytest.raises(relief.InputError) as e:
        relief.simulate(protocol_path, "nosuch:x=1", data=tmp_path / "z")
    assert [str(e.value)] == expected


def test_generate_grid_from_arrays(tmp_path):
    thetas = np.arange(20, 61, 20)
    summary = relief.generate_stimuli(
        tmp_path / "set", grid={"mode": ["diffuse", "2.5d"], "theta": thetas},
        s=0.09, size=(24, 16))
    assert summary.total == 6 and summary.rendered == 6
    m = summary.manifest
    assert m["mode"] == ["diffuse"] * 3 + ["2.5d"] * 3
    assert m["theta_deg"] == [20, 40, 60] * 2
    assert m["width_px"] == [24] * 6 and m["height_px"] == [16] * 6
    # Each file is the render of its cell.
    for i, path in enumerate(m["path"]):
        r = relief.render("builtin:plaster", mode=m["mode"][i], s=0.09,
                          theta=m["theta_deg"][i], size=(24, 16))
        np.testing.assert_array_equal(relief.read_image(path), r.stored())
        assert m["contrast"][i] == pytest.approx(r.statistics().contrast, rel=1e-15)
    again = relief.generate_stimuli(
        tmp_path / "set", grid={"mode": ["diffuse", "2.5d"], "theta": thetas},
        s=0.09, size=(24, 16))
    assert again.rendered == 0 and again.up_to_date == 6
    # A list of stimuli, and bad input.
    listed = relief.generate_stimuli(
        tmp_path / "list", stimuli=[{"mode": "warp"}, {"mode": "diffuse", "theta": 30}],
        size="8x8")
    assert listed.total == 2
    with pytest.raises(relief.InputError,
                       match="stimulus 1: mode 'shiny' is not warp, diffuse"):
        relief.generate_stimuli(tmp_path / "bad", stimuli=[{"mode": "shiny"}])
    with pytest.raises(relief.InputError, match="exactly one"):
        relief.generate_stimuli(tmp_path / "bad")


def test_generate_protocol_equals_cli(cli, source_dir, tmp_path):
    protocol = os.path.join(source_dir, "protocols", "modes-paired.toml")
    cli.ok("stimuli", protocol, "--out", tmp_path / "cli", "--quiet")
    summary = relief.generate_stimuli(tmp_path / "py", protocol=protocol)
    assert summary.rendered == summary.total > 0
    with open(tmp_path / "cli" / "manifest.tsv") as a, open(summary.manifest_path) as b:
        assert a.read() == b.read()
