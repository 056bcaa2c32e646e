"""The report of a study: every trial in a CSV, a JSON summary with provenance, the best entry as
a zoo hyperparameter file, and the history plot."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

__all__ = ["plot_history", "write_report"]


def write_report(
    study: Any, out: Path, env_id: str, timesteps: int, n_evaluations: int, eval_episodes: int
) -> None:
    """Write ``trials_<env>.csv``, ``summary_<env>.json``, ``best_<env>.yml`` and ``history_<env>.png``."""
    import yaml

    from agents.io import atomic_write_text
    from agents.provenance import environment_info

    rows = []
    for t in study.trials:
        rows.append(
            {
                "number": t.number,
                "state": t.state.name,
                "value": t.value,
                "seconds": t.duration.total_seconds() if t.duration else None,
                **t.params,
            }
        )
    keys: list[str] = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=keys, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(out / f"trials_{env_id}.csv", buffer.getvalue())
    complete = [t for t in study.trials if t.state.name == "COMPLETE"]
    seconds = sum(t.duration.total_seconds() for t in study.trials if t.duration)
    summary = {
        "env_id": env_id,
        "trials": len(study.trials),
        "complete": len(complete),
        "pruned": sum(t.state.name == "PRUNED" for t in study.trials),
        "timesteps_per_trial": timesteps,
        "validations_per_trial": n_evaluations,
        "validation_episodes": eval_episodes,
        "wall_seconds": round(seconds, 1),
        **environment_info(),
    }
    if complete:
        best = study.best_trial
        summary["best_value"] = best.value
        summary["best_number"] = best.number
        atomic_write_text(
            out / f"best_{env_id}.yml",
            yaml.safe_dump({env_id: best.user_attrs["hyperparams"]}, sort_keys=False),
        )
    atomic_write_text(out / f"summary_{env_id}.json", json.dumps(summary, indent=2, default=str))
    plot_history(study, out / f"history_{env_id}.png", env_id)


def plot_history(study: Any, path: Path, env_id: str) -> None:
    """Validation return of every trial against its number (pruned trials at their last report)."""
    try:
        import matplotlib
    except ImportError:  # the plot is optional (extra "render")
        return
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.6), constrained_layout=True)
    best = -float("inf")
    for t in study.trials:
        if t.state.name == "COMPLETE":
            ax.plot(t.number, t.value, "o", color="C0", ms=4)
            best = max(best, t.value)
            ax.plot(t.number, best, "_", color="C3", ms=10)
        elif t.state.name == "PRUNED" and t.intermediate_values:
            last = t.intermediate_values[max(t.intermediate_values)]
            ax.plot(t.number, last, "x", color="0.5", ms=4)
    ax.plot([], [], "o", color="C0", label="complete: last validation")
    ax.plot([], [], "x", color="0.5", label="pruned: last report")
    ax.plot([], [], "_", color="C3", label="best so far")
    ax.set_yscale("symlog", linthresh=10.0)
    ax.set_xlabel("trial")
    ax.set_ylabel("mean validation return (raw)")
    ax.set_title(f"Optuna search, PPO on {env_id}")
    ax.legend(fontsize="small")
    from agents.io import atomic_savefig

    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)
