"""The README publishes what the committed result files say (no hand-copied drift)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
STANDARD = ROOT / "experiments" / "results" / "standard"
TUNE = ROOT / "experiments" / "results" / "tune2"


ENV_IDS = yaml.safe_load((STANDARD / "config.yaml").read_text())["envs"]


def _table_rows(text: str) -> list[str]:
    cells = [f" | {env_id} | " for env_id in ENV_IDS]
    return [
        line
        for line in text.splitlines()
        if line.startswith("| ") and any(c in line for c in cells)
    ]


def test_readme_benchmark_table_is_the_committed_benchmark() -> None:
    text = (STANDARD / "benchmark.md").read_text()
    published = _table_rows(text)
    # zero, random, scripted, ppo, mpc per id, less the cells benchmark.md lists as incomplete
    missing = re.search(r"\*\*Incomplete\*\*: (\d+) runs", text)
    assert len(published) == 5 * len(ENV_IDS) - (int(missing.group(1)) if missing else 0)
    readme_rows = _table_rows((ROOT / "README.md").read_text())
    for row in published:
        assert row in readme_rows, row


def test_readme_wall_time_is_the_recorded_one() -> None:
    sessions = json.loads((STANDARD / "sessions.json").read_text())
    minutes = sum(s["seconds"] for s in sessions) / 60
    assert minutes < 60  # the standard config's budget (issue: under 60 minutes on 2 cores)
    assert f"**{minutes:.1f} min**" in (ROOT / "README.md").read_text()


def test_ppo_yml_holds_the_searched_winners() -> None:
    entries = yaml.safe_load((ROOT / "experiments" / "hyperparams" / "ppo.yml").read_text())
    searched = [env_id for env_id in ENV_IDS if (TUNE / f"best_{env_id}.yml").is_file()]
    assert searched == ["ReleqPlanarBody-v0", "ReleqSatellite-v0"]
    # the vehicle's entry is the satellite's, copied (ppo.yml says so): not searched
    assert entries["ReleqUnderwaterVehicle-v0"] == entries["ReleqSatellite-v0"]
    for env_id in searched:
        best = yaml.safe_load((TUNE / f"best_{env_id}.yml").read_text())[env_id]
        entry = entries[env_id]
        for key, value in best.items():
            if key == "policy_kwargs":  # the file wraps the long line; compare without blanks
                assert value.replace(" ", "") == entry[key].replace(" ", ""), (env_id, key)
            elif isinstance(value, float):
                assert abs(entry[key] - value) <= 1e-3 * abs(value), (env_id, key)
            else:
                assert entry[key] == value, (env_id, key)
        assert set(entry) - set(best) <= {"n_timesteps"}, env_id
