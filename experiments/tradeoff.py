"""Time to target against control effort: one point per agent and setting, both environments.

Usage::

    python -m experiments.tradeoff [--quick] [--initial 0.2] [--target 0.4] [--ppo GLOB ...]
                                   [--envs ID ...] [--out DIR]

Every point is one episode of the shared evaluation loop (:func:`agents.evaluation.run_episode`)
from the relative equilibrium at ``--initial`` speed to ``--target`` (no perturbation, so one
episode per setting is the whole story), evaluation seed ``10_000``, on every id of
:func:`releq_gym.env_ids` (or ``--envs``):

* the scripted ``speed_control`` agent at ``eps`` in ``{0.05, 0.1, 0.2, 0.3}`` (``rho`` tracking
  the target, the agent's default), and its ``mode="fastest"`` (per-primitive ``eps`` and
  ``rho``, the largest step under the force bound; setting ``fastest``); an episode lasts as
  long as the speed change needs at ``|rho| = 2`` plus three primitives;
* the MPC at several horizons (and, in the full run, two larger force weights to show its own
  effort/time trade-off); its episodes last ``--mpc-duration`` time units;
* PPO at every trained checkpoint found by ``--ppo`` globs (default: ``runs/ppo/<env>/seed_*``
  and ``<out>/*/runs/ppo/<env>/seed_*``): of each finished run (one with a
  ``model.zip``) the final ``model.zip`` and the validation-best ``best_model.zip``; a glob may
  also name ``.zip`` files directly. Runs still training are skipped. Episodes have the default
  length ``64 pi``; skipped with a note when there is no checkpoint.

``time_to_target``, ``control_effort`` (``int |u|^2 dt`` over the episode) and ``peak_force`` are
the evaluation loop's metrics (speed tolerance :data:`agents.evaluation.SPEED_TOLERANCE`). Episodes
of different agents have different lengths and the scripted agent keeps stabilising after it
arrives, so the plot uses ``effort_to_target``, the same integral up to ``time_to_target`` (and the
table shows both). A setting that never reaches the target is drawn at the top edge with an open
marker at its episode effort, ``inf`` in the table.

Outputs: ``tradeoff.png``, ``tradeoff.csv`` and ``tradeoff.md`` in ``--out`` (default: the
package's ``experiments/results``, :func:`experiments.data.packaged_path`). A checkpoint that does
not load (a file error or a configuration error of the loader) becomes a note row.
"""

from __future__ import annotations

import argparse
import csv
import glob
import io
import math
import pickle
import time
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym

from agents.io import atomic_savefig, atomic_write_text

EVAL_SEED = 10_000
PRIMITIVE = 4.0 * math.pi
DEFAULT_DURATION = 64.0 * math.pi  # the environments' default episode (PPO is trained on it)
COLUMNS = (
    "env_id",
    "agent",
    "setting",
    "reached",
    "time_to_target",
    "effort_to_target",
    "peak_force_to_target",
    "control_effort",
    "peak_force",
    "final_speed_error",
    "mean_pose_error",
    "final_pose_error",
    "mean_transverse_velocity",
    "duration",
    "wall_per_time_unit",
    "solve_seconds_mean",
    "solve_seconds_max",
    "n_solves",
    "n_failures",
    "note",
)


class _ForceRecorder(gym.Wrapper):
    """Records ``(t, force)`` after every step, for the effort spent until the target is reached."""

    def reset(self, **kwargs):
        self.log: list[tuple[float, Any]] = []
        return self.env.reset(**kwargs)

    def step(self, action):
        out = self.env.step(action)
        self.log.append((float(out[4]["t"]), out[4]["force"].copy()))
        return out


def _episode(env_id: str, make, duration: float, initial: float, target: float) -> dict[str, Any]:
    """One evaluation-loop episode plus ``effort_to_target`` and ``peak_force_to_target``."""
    from agents.evaluation import run_episode

    env = _ForceRecorder(gym.make(env_id, duration=duration))  # round(duration / dt) steps
    try:
        agent = make(env)
        metrics = run_episode(
            env, agent, EVAL_SEED, options={"initial_speed": initial, "target_speed": target}
        )
    finally:
        env.close()
    base: Any = env.unwrapped
    dt = float(base.dt)
    t_hit = metrics["time_to_target"]
    effort = peak = 0.0
    for t, u in env.log:
        if t > t_hit + 1e-9:
            break
        effort += float(u @ u) * dt
        peak = max(peak, float(abs(u).max()))
    metrics["effort_to_target"] = effort if math.isfinite(t_hit) else math.nan
    metrics["peak_force_to_target"] = peak if math.isfinite(t_hit) else math.nan
    return metrics


def _row(env_id: str, agent: str, setting: str, m: dict[str, Any], note: str = "") -> dict:
    row = {
        "env_id": env_id,
        "agent": agent,
        "setting": setting,
        "reached": bool(math.isfinite(m["time_to_target"])),
        "note": note,
    }
    for key in COLUMNS:
        if key in row:
            continue
        if key in m:
            row[key] = m[key]
        elif f"agent_{key}" in m:
            row[key] = m[f"agent_{key}"]
        else:
            row.setdefault(key, math.nan)
    return row


def scripted_points(env_id: str, eps_values: Sequence[float], initial: float, target: float):
    """Scripted agent rows (or one note row when the agent is not available): the fixed-eps agent
    at each ``eps``, then the bound-aware ``mode="fastest"`` agent (per-primitive eps and rho, the
    largest step under the force bound) from ``eps = 0.1``."""
    from agents.registry import make_agent

    rows = []
    settings = [(f"eps={eps:g}", eps, "fixed") for eps in eps_values]
    settings.append(("fastest", 0.1, "fastest"))
    for label, eps, mode in settings:
        primitives = math.ceil(abs(target - initial) / (2.0 * eps * eps)) + 3
        duration = primitives * PRIMITIVE
        try:
            m = _episode(
                env_id,
                lambda env, e=eps, md=mode: make_agent("scripted", env, epsilon=e, mode=md),
                duration,
                initial,
                target,
            )
        except ImportError as error:
            note = f"skipped: {error}"
            return [{"env_id": env_id, "agent": "scripted", "setting": "-", "note": note}]
        rows.append(_row(env_id, "scripted", label, m))
        print(f"  scripted {label}: t={m['time_to_target']:.1f} effort={m['control_effort']:.3g}")
    return rows


def mpc_points(env_id: str, settings: Sequence[tuple[str, dict]], duration: float, initial, target):
    """MPC rows, one per ``(label, config overrides)``."""
    try:
        import casadi  # noqa: F401
    except ImportError as error:
        return [{"env_id": env_id, "agent": "mpc", "setting": "-", "note": f"skipped: {error}"}]
    from agents.mpc import MPCAgent

    rows = []
    for label, overrides in settings:
        m = _episode(env_id, lambda env, o=overrides: MPCAgent(env, o), duration, initial, target)
        rows.append(_row(env_id, "mpc", label, m))
        print(
            f"  mpc {label}: t={m['time_to_target']:.2f} effort={m['control_effort']:.3g} "
            f"solve mean={m.get('agent_solve_seconds_mean', math.nan):.3f}s"
        )
    return rows


#: What a broken checkpoint raises while loading (reported as a note row).
_LOAD_ERRORS = (
    ValueError,
    TypeError,
    KeyError,
    OSError,
    EOFError,
    zipfile.BadZipFile,
    pickle.UnpicklingError,
)


def _ppo_models(env_id: str, patterns: Sequence[str] | None, results: Path) -> list[Path]:
    if patterns is None:
        root = Path.cwd()
        patterns = [
            str(root / "runs" / "ppo" / env_id / "seed_*"),
            str(results / "*" / "runs" / "ppo" / env_id / "seed_*"),
        ]
    found: list[Path] = []
    for pattern in patterns:
        for run in sorted(glob.glob(pattern.format(env=env_id))):
            run_path = Path(run)
            if run_path.is_file() and run_path.suffix == ".zip":
                found.append(run_path)
                continue
            if not (run_path / "model.zip").is_file():
                continue  # training still running (its checkpoints/ are resume points, skipped)
            candidates = [run_path / "best_model.zip", run_path / "model.zip"]
            found.extend(c for c in candidates if c.is_file())
    return list(dict.fromkeys(found))


def ppo_points(
    env_id: str,
    patterns: Sequence[str] | None,
    duration: float,
    initial: float,
    target: float,
    results: Path,
) -> list[dict[str, Any]]:
    """PPO rows, one per checkpoint (or one note row when none is found).

    ``results``: the folder whose ``*/runs/ppo/<env>/seed_*`` runs are found without ``patterns``.
    """
    models = _ppo_models(env_id, patterns, results)
    if not models:
        return [
            {
                "env_id": env_id,
                "agent": "ppo",
                "setting": "-",
                "note": "skipped: no trained PPO checkpoint found (pass --ppo GLOB)",
            }
        ]
    from agents.loading import load_sb3_agent

    rows = []
    for path in models:
        label = f"{path.parent.name}/{path.stem}"
        if len(path.parents) > 4 and path.parents[3].name == "runs":
            # <results>/<folder>/runs/ppo/<env>/seed_k/<stem>.zip: name the folder (standard,
            # robust_ppo, ...), several folders can hold a seed_k of the same id
            label = f"{path.parents[4].name}/{label}"
        try:
            m = _episode(
                env_id,
                lambda env, p=path: load_sb3_agent(p, env, algo="ppo"),
                duration,
                initial,
                target,
            )
        except _LOAD_ERRORS as error:  # a broken checkpoint is a note, not a crash
            note = f"failed: {error}"
            rows.append({"env_id": env_id, "agent": "ppo", "setting": label, "note": note})
            continue
        rows.append(_row(env_id, "ppo", label, m, note=str(path)))
        print(f"  ppo {label}: t={m['time_to_target']:.1f} effort={m['control_effort']:.3g}")
    return rows


# ---------------------------------------------------------------------------------- outputs
def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return ""
        if math.isinf(value):
            return "inf"
        return f"{value:.4g}"
    return str(value)


def write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    """All rows, every column of :data:`COLUMNS`."""
    handle = io.StringIO()
    writer = csv.DictWriter(handle, fieldnames=COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _fmt(row.get(k, "")) for k in COLUMNS})
    atomic_write_text(path, handle.getvalue())


def write_markdown(rows: list[dict[str, Any]], path: Path, header: str) -> None:
    """One table per environment plus the notes."""
    shown = [
        ("agent", "agent"),
        ("setting", "setting"),
        ("time_to_target", "time to target"),
        ("effort_to_target", "effort to target"),
        ("peak_force_to_target", "peak |u_i| to target"),
        ("control_effort", "episode effort"),
        ("peak_force", "episode peak |u_i|"),
        ("final_speed_error", "final speed err"),
        ("mean_pose_error", "mean pose err"),
        ("duration", "episode"),
        ("wall_per_time_unit", "wall s / time unit"),
        ("solve_seconds_mean", "s / re-plan (mean)"),
        ("solve_seconds_max", "s / re-plan (max)"),
        ("n_failures", "failed solves"),
    ]
    lines = [header, ""]
    for env_id in list(dict.fromkeys(r["env_id"] for r in rows)):
        env_rows = [r for r in rows if r["env_id"] == env_id and "time_to_target" in r]
        lines += [f"## {env_id}", ""]
        lines.append("| " + " | ".join(title for _, title in shown) + " |")
        lines.append("|" + "---|" * len(shown))
        for r in env_rows:
            lines.append("| " + " | ".join(_fmt(r.get(k, "")) for k, _ in shown) + " |")
        notes = [r for r in rows if r["env_id"] == env_id and "time_to_target" not in r]
        for r in notes:
            lines.append(f"\n- {r['agent']} {r.get('setting', '')}: {r['note']}")
        lines.append("")
    atomic_write_text(path, "\n".join(lines) + "\n")


def plot(rows: list[dict[str, Any]], path: Path, title: str) -> None:
    """Time to target (log) against control effort (log), one panel per environment."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = {"scripted": ("o", "tab:blue"), "mpc": ("s", "tab:red"), "ppo": ("^", "tab:green")}
    env_ids = list(dict.fromkeys(r["env_id"] for r in rows))
    fig, axes = plt.subplots(1, len(env_ids), figsize=(6 * len(env_ids), 4.8), squeeze=False)
    for ax, env_id in zip(axes[0], env_ids, strict=True):
        env_rows = [r for r in rows if r["env_id"] == env_id and "time_to_target" in r]
        finite = [r["time_to_target"] for r in env_rows if r["reached"]]
        top = max(finite + [r["duration"] for r in env_rows] + [1.0]) * 1.5
        placed: list[tuple[float, float]] = []
        for agent, (marker, color) in styles.items():
            pts = [r for r in env_rows if r["agent"] == agent]
            if not pts:
                continue
            for r in pts:
                x = r["effort_to_target"] if r["reached"] else r["control_effort"]
                x = max(x, 1e-6)
                y = r["time_to_target"] if r["reached"] else top
                ax.scatter(
                    x,
                    max(y, 1e-2),
                    marker=marker,
                    s=50,
                    facecolors=color if r["reached"] else "none",
                    edgecolors=color,
                    zorder=3,
                )
                if r["reached"] and agent != "ppo":  # PPO's many checkpoints: see the table
                    here = (math.log10(x), math.log10(max(y, 1e-2)))
                    near = sum(
                        abs(here[0] - p[0]) < 0.15 and abs(here[1] - p[1]) < 0.08 for p in placed
                    )
                    placed.append(here)
                    ax.annotate(
                        r["setting"],
                        (x, max(y, 1e-2)),
                        fontsize=7,
                        xytext=(4, 3 - 8 * near),  # stack the labels of nearby points
                        textcoords="offset points",
                    )
            missed = sum(not r["reached"] for r in pts)
            label = f"{agent} ({len(pts)} point{'s' * (len(pts) > 1)}"
            label += f", {missed} never reached: open, top edge)" if missed else ")"
            ax.scatter([], [], marker=marker, color=color, label=label)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"control effort to target $\int_0^{t_{target}} |u|^2\,dt$")
        ax.set_ylabel("time to target (time units)")
        ax.set_title(env_id)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=130)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the settings, write the table, CSV and plot."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer settings, shorter MPC episodes")
    parser.add_argument("--initial", type=float, default=0.2, help="initial speed on the RE")
    parser.add_argument("--target", type=float, default=0.4, help="target speed")
    parser.add_argument("--mpc-duration", type=float, default=None, help="MPC episode (time units)")
    parser.add_argument(
        "--ppo", nargs="*", default=None, help="globs of PPO run dirs or .zips ({env} = id)"
    )
    parser.add_argument(
        "--envs", nargs="+", default=None, help="environment ids (default: releq_gym.env_ids())"
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="output directory (default: experiments/results)"
    )
    args = parser.parse_args(argv)

    import releq_gym
    from experiments.data import packaged_path

    results = packaged_path("results")
    out: Path = results if args.out is None else args.out
    env_ids: list[str] = list(releq_gym.env_ids()) if args.envs is None else list(args.envs)

    eps_values: tuple[float, ...]
    mpc_settings: list[tuple[str, dict[str, Any]]]
    if args.quick:
        eps_values = (0.1, 0.3)
        mpc_settings = [("H=10x4", {"horizon": 10}), ("H=25x4", {"horizon": 25})]
        mpc_duration = args.mpc_duration or 20.0
    else:
        eps_values = (0.05, 0.1, 0.2, 0.3)
        mpc_settings = [
            ("H=5x4", {"horizon": 5}),
            ("H=10x4", {"horizon": 10}),
            ("H=25x4", {"horizon": 25}),
            ("H=50x4", {"horizon": 50}),
            ("H=25x4 w_force x100", {"horizon": 25, "cost": {"scale": {"w_force": 100.0}}}),
            ("H=25x4 w_force x1e4", {"horizon": 25, "cost": {"scale": {"w_force": 1.0e4}}}),
            ("H=25x4 w_force x1e5", {"horizon": 25, "cost": {"scale": {"w_force": 1.0e5}}}),
        ]
        mpc_duration = args.mpc_duration or 40.0
    out.mkdir(parents=True, exist_ok=True)
    started = time.strftime("%Y-%m-%d %H:%M", time.gmtime())
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    for env_id in env_ids:
        print(f"{env_id}: speed {args.initial} -> {args.target}")
        rows += scripted_points(env_id, eps_values, args.initial, args.target)
        rows += mpc_points(env_id, mpc_settings, mpc_duration, args.initial, args.target)
        rows += ppo_points(env_id, args.ppo, DEFAULT_DURATION, args.initial, args.target, results)
    elapsed = time.perf_counter() - t0
    from agents.evaluation import SPEED_TOLERANCE

    command = "python -m experiments.tradeoff" + (" --quick" if args.quick else "")
    first: Any = gym.make(env_ids[0]).unwrapped
    weights = first.reward_weights
    header = (
        f"# Time to target vs control effort\n\n`{command}` (initial speed {args.initial}, target "
        f"{args.target}, speed tolerance {SPEED_TOLERANCE}), {started} UTC, {elapsed:.0f} s. One "
        f"episode per setting from the relative equilibrium (seed {EVAL_SEED}, no perturbation). "
        "Effort is int |u|^2 dt of the applied force, up to the time to target (plotted) and over "
        "the whole episode; 'episode' is the episode length in time "
        "units (a setting that never reaches the target shows time to target inf). MPC: "
        "`H=NxK` is N grid intervals of K control steps; `w_force xF` multiplies the reward's "
        "force weight in the MPC cost. Solve times are wall seconds per re-plan on a shared "
        f"2-core machine. Reward weights (also the MPC's cost weights): {weights}."
    )
    write_csv(rows, out / "tradeoff.csv")
    write_markdown(rows, out / "tradeoff.md", header)
    plot(rows, out / "tradeoff.png", f"{args.initial} -> {args.target}, one episode per point")
    print(f"wrote {out / 'tradeoff.md'}, tradeoff.csv, tradeoff.png ({elapsed:.0f} s)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
