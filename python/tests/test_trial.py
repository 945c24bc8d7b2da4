"""footstrike.read_trial against `footstrike-replay --json` on the committed trials."""

from __future__ import annotations

import json
import math
import re
import subprocess

import numpy as np
import pytest

import footstrike
from conftest import REPO

TRIALS = sorted((REPO / "data" / "gait").glob("*/*.toml"))


@pytest.mark.parametrize("manifest", TRIALS, ids=[p.stem for p in TRIALS])
def test_read_trial_equals_the_replays_json_lines(daemon, replay_bin, manifest):
    out = subprocess.run(
        [str(replay_bin), str(manifest), "--prefix", daemon.prefix, "--speed", "0", "--json",
         "--ready-timeout", "30", "--result-timeout", "30"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode in (0, 1), out.stderr
    replayed = [json.loads(line) for line in out.stdout.splitlines()]
    touchdowns = footstrike.read_trial(manifest)
    assert len(touchdowns) == len(replayed) > 0
    # The same keys and values; floats compared exactly (JSON keeps every bit of a double).
    assert list(touchdowns) == replayed


def test_touchdowns_have_their_fields_and_a_data_frame():
    pd = pytest.importorskip("pandas")
    manifest = REPO / "data/gait/opensim-hamner2010-running/subject02_running.toml"
    tds = footstrike.read_trial(manifest)
    assert tds.name == "Hamner subject 2 treadmill running (opensim-models)"
    first = tds[0]
    for key in ("id", "time", "foot", "status", "strike_pattern", "state", *footstrike.RESULT_KEYS):
        assert key in first, key
    assert first["foot"] in ("left", "right")
    assert first["strike_pattern"] in ("RFS", "MFS", "FFS")
    assert set(first["state"]) == {"strike_index", "strike_source", "q", "qdot", "body_id", "source", "sequence"}
    df = tds.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == len(tds)
    for col in ("time", "foot", "strike_index", "q_beta", "qdot_y_A", "cmske_ratio", "impulse_n", "qdot_plus_gamma"):
        assert col in df.columns, col
    assert df["cmske_ratio"].iloc[0] == first["cmske_ratio"]
    assert df["q_beta"].iloc[3] == tds[3]["state"]["q"][3]


def test_the_subjects_body_by_default():
    # As footstrike-replay registers it: Table 1 scaled to the manifest's mass and height.
    manifest = REPO / "data/gait/opensim-rajagopal-running/run4.toml"
    text = manifest.read_text()
    mass, height = (float(re.search(rf"^{k} = ([0-9.]+)", text, re.M)[1]) for k in ("mass_kg", "height_m"))
    own = footstrike.Body.scaled_to(mass, height)
    default = footstrike.read_trial(manifest)
    assert list(default) == list(footstrike.read_trial(manifest, body=own))
    paper = footstrike.read_trial(manifest, body=footstrike.Body.table_1())
    assert [t["state"] for t in paper] == [t["state"] for t in default]
    assert paper[0]["effective_mass"] != default[0]["effective_mass"]
    first = default[0]["state"]
    r = footstrike.evaluate(first["q"], first["qdot"], first["strike_index"], body=own)
    assert r["cmske_ratio"] == default[0]["cmske_ratio"]
    assert not math.isnan(r["effective_mass"])


@pytest.mark.parametrize("manifest", TRIALS, ids=[p.stem for p in TRIALS])
def test_a_recorded_trials_states_through_evaluate_give_its_results(manifest):
    # Every touchdown of a real recording at once: the batched model (four rows at a time)
    # gives each one the bits of the replay's own evaluation, with the subject's body.
    text = manifest.read_text()
    mass, height = (float(re.search(rf"^{k} = ([0-9.]+)", text, re.M)[1]) for k in ("mass_kg", "height_m"))
    own = footstrike.Body.scaled_to(mass, height)
    tds = [t for t in footstrike.read_trial(manifest) if "state" in t]
    assert len(tds) >= 4
    q = np.array([t["state"]["q"] for t in tds])
    qdot = np.array([t["state"]["qdot"] for t in tds])
    s = np.array([t["state"]["strike_index"] for t in tds])
    r = footstrike.evaluate(q, qdot, s, body=own)
    for i, t in enumerate(tds):
        assert r["status"][i] == t["status"], i
        for key in footstrike.RESULT_KEYS:
            got, want = np.asarray(r[key][i], dtype=np.float64), np.asarray(t[key], dtype=np.float64)
            assert (got.view(np.uint64) == want.view(np.uint64)).all(), (i, key, got, want)


def test_a_missing_manifest_is_a_trial_error(tmp_path):
    with pytest.raises(footstrike.TrialError):
        footstrike.read_trial(tmp_path / "nothing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[subject]\nmass_kg = 70.0\n')
    with pytest.raises(footstrike.TrialError):
        footstrike.read_trial(bad)
