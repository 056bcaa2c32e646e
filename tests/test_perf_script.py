"""experiments.perf --quick runs end to end and writes well-formed results (timings not checked)."""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from experiments import perf  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def test_quick_run_end_to_end(tmp_path):
    json_path = tmp_path / "results" / "perf.json"
    markdown_path = tmp_path / "perf.md"
    command = [
        sys.executable,
        "-m",
        "experiments.perf",
        "--quick",
        "--no-progress",
        "--json",
        str(json_path),
        "--markdown",
        str(markdown_path),
    ]
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    for title in (
        "(a) Single",
        "(b) Batched",
        "(c) SB3 PPO",
        "(d) Peak memory",
        "(e) SE(3)",
        "Targets",
    ):
        assert title in result.stdout
    assert "AMD" in result.stdout or "cpu=" in result.stdout

    results = json.loads(json_path.read_text())
    assert not list(json_path.parent.glob(".*.tmp"))  # atomic write left no temporary file
    assert {
        "machine",
        "settings",
        "single",
        "batched",
        "ppo",
        "memory",
        "breakdown",
        "targets",
        "duration_s",
    } <= set(results)
    for key in ("cpu", "logical_cores", "python", "numpy", "numba", "gymnasium"):
        assert results["machine"][key]
    ids = list(perf.OUR_IDS)
    assert results["settings"]["quick"] is True

    single = {row["env_id"]: row for row in results["single"]}
    assert set(single) == {*ids, "Pendulum-v1", "CartPole-v1"}
    assert single["Pendulum-v1"]["ratio_pendulum"] == pytest.approx(1.0)
    for row in single.values():
        assert row["steps_per_s"] > 0 and len(row["samples"]) == results["settings"]["repeats"]

    sizes = results["settings"]["batch_sizes"]
    variant_sizes = results["settings"]["variant_sizes"]
    batched = {(r["env_id"], r["num_envs"], r["variant"]): r for r in results["batched"]}
    expected = {(env_id, n, "default") for env_id in (*ids, "CartPole-v1") for n in sizes}
    expected |= {
        (env_id, n, variant)
        for env_id in ids
        for n in variant_sizes
        for variant in ("one_thread", "full_info")
    }
    assert set(batched) == expected
    for (env_id, _, variant), row in batched.items():
        assert row["steps_per_s"] > 0
        if env_id == "CartPole-v1":
            assert row["vector_env"] == "CartPoleVectorEnv"
        else:
            assert row["vector_env"] != "SyncVectorEnv"  # the native batched environment
            assert row["flops_per_step"] > 500 and row["gflops"] > 0
            assert 0 < row["peak_fraction"] < 1
            assert row["info"] == ("full" if variant == "full_info" else "lazy")
            assert row["threads"] == 1 or variant != "one_thread"

    ppo = results["ppo"]
    assert {row["env_id"] for row in ppo} == {*ids, "Pendulum-v1"}
    assert len(ppo) == 1 + 2 * len(ids) and all(row["steps_per_s"] > 0 for row in ppo)

    memory = {row["env_id"]: row for row in results["memory"]}
    assert set(memory) == {*ids, "CartPole-v1"}
    for row in memory.values():
        assert "error" not in row, row.get("error")
        assert row["num_envs"] == results["settings"]["memory_n"]
        assert row["tracemalloc_peak_mib"] > 0

    names = [target["name"] for target in results["targets"]]
    relative = {t["name"]: t for t in results["targets"] if t["name"].startswith("(e) ")}
    # (a) and (c) per id; (b) needs N=1024, not in --quick; (e) per SE(3) id, other id and case
    assert len(names) - len(relative) == 2 * len(ids)
    groups = {r["env_id"]: r["group"] for r in results["batched"]}
    se3 = [i for i in ids if groups[i] == "SE(3)"]
    others = [i for i in ids if groups[i] in ("SE(2)", "SO(3)")]
    cases = 1 + len(
        {(r["variant"], r["num_envs"]) for r in results["batched"] if r["env_id"] in ids}
    )
    assert se3 and others and len(relative) == len(se3) * len(others) * cases
    for env_id in se3:  # each is the median of the two ids' ratios within a round
        for other in others:
            n = sizes[-1]
            for name, rows in (
                ("single", (single[env_id], single[other])),
                (f"batched N={n} default", (batched[(env_id, n, "default")],
                                            batched[(other, n, "default")])),
            ):  # fmt: skip
                got = relative[f"(e) {env_id} {name} over {other}"]
                ratios = [a / b for a, b in zip(rows[0]["samples"], rows[1]["samples"])]
                assert got["value"] == pytest.approx(statistics.median(ratios))
                assert got["target"] == 0.5
    assert all(isinstance(target["met"], bool) for target in results["targets"])

    markdown = markdown_path.read_text()
    assert markdown.startswith("# Performance benchmark")
    assert markdown.count("| env |") == 6 and "| target |" in markdown
    parts = {row["env_id"]: row for row in results["breakdown"]}
    assert set(parts) == set(ids)
    for row in parts.values():  # the parts add up, each is a positive time
        assert row["step_ns"] > 0 and row["kernel_ns"] > 0 and row["integrator_ns"] > 0
        assert row["evaluation_ns"] > 0 and row["autoreset_ns"] > 0
        inside = row["rows_ns"] + row["integrator_ns"] + row["evaluation_ns"] + row["autoreset_ns"]
        assert inside == pytest.approx(row["kernel_ns"])  # the autoresets are inside the kernel
        assert row["python_ns"] + row["kernel_ns"] == pytest.approx(row["step_ns"])
    assert "Machine:" in markdown
    caches = results["machine"]["caches"]  # where Linux reports them, the line names them
    assert ("caches a core sees: " in markdown) == bool(caches)
    for name, size in caches.items():
        assert name == "L1i" or f"{name} {size}" in markdown


def test_flop_counts_follow_the_groups():
    """The counted flops per env-step: SE(3) (the vehicle's diagonal inertia) does about 1.5-3x the
    arithmetic of SO(3), SO(3) more than SE(2) (its bracket and exponential have more terms);
    counts are exact, repeatable."""
    from experiments.perf.flops import flops_per_step, peak_gflops

    counts = {env_id: flops_per_step(env_id)["flops"] for env_id in perf.OUR_IDS}
    planar, satellite, vehicle = (
        counts["ReleqPlanarBody-v0"],
        counts["ReleqSatellite-v0"],
        counts["ReleqUnderwaterVehicle-v0"],
    )
    assert 800 < planar < satellite < vehicle and 1.5 < vehicle / satellite < 3.0
    assert flops_per_step("ReleqSatellite-v0")["flops"] == satellite
    peak = peak_gflops("cpu MHz\t\t: 2000.000\nflags\t\t: fpu avx2 fma avx512f\n", cores=2)
    assert peak["per_core_gflops"] == pytest.approx(2.0 * 8 * 2 * 2)
    assert peak["gflops"] == pytest.approx(2 * 64.0)
    assert peak_gflops("flags\t: sse2\n", cores=1)["gflops"] is None  # no clock: unknown


def test_write_atomic_replaces(tmp_path):
    from agents.io import atomic_write_text  # the one atomic writer perf uses

    path = tmp_path / "out.json"
    atomic_write_text(path, "1")
    atomic_write_text(path, "2")
    assert path.read_text() == "2"
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def test_cpu_caches_read_a_sysfs_tree(tmp_path):
    """Each index directory's level, type and size become one entry; a missing tree gives none."""
    from agents.provenance import cpu_caches

    for index, (level, kind, size) in enumerate(
        [("1", "Data", "48K"), ("1", "Instruction", "32K"), ("2", "Unified", "1024K"),
         ("3", "Unified", "32768K")]
    ):  # fmt: skip
        entry = tmp_path / f"index{index}"
        entry.mkdir()
        for name, value in (("level", level), ("type", kind), ("size", size)):
            (entry / name).write_text(value + "\n")
    assert cpu_caches(str(tmp_path)) == {"L1d": "48K", "L1i": "32K", "L2": "1024K", "L3": "32768K"}
    assert cpu_caches(str(tmp_path / "absent")) == {}
