"""Learning curves of a benchmark: return and final speed error against training timesteps.

For every trained agent and environment of a benchmark directory (``runs/<label>/<env>/seed_*/``)
the periodic validation during training (``evaluations.npz``: validation seeds
``5000 + k``) is averaged over episodes per seed, then shown as the mean over seeds with a 95%
percentile-bootstrap interval of that mean (over seeds). The scripted agent's level is a dashed
horizontal line and the zero-force agent's a dotted one, both measured on **the same validation
episodes** (seeds ``5000 + k``, the runs' environment keywords) when the plot is drawn, so that a
curve and a line are directly comparable (:func:`validation_levels`; a few seconds).

Usage::

    python -m experiments.learning_curves experiments/results/standard [--out FILE.png]
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .stats import stratified_bootstrap_ci

__all__ = ["load_curves", "plot_learning_curves", "validation_levels", "main"]


def load_curves(benchmark_dir: str | Path) -> dict[tuple[str, str], dict[str, Any]]:
    """Validation curves per (agent label, env id), aligned on the timesteps all seeds share.

    Returns:
        ``{(label, env): {"timesteps": (T,), "returns": (S, T), "speed_errors": (S, T),
        "episodes": validation episodes per point, "env_kwargs": the runs' env keywords}}``.
    """
    runs = Path(benchmark_dir) / "runs"
    curves: dict[tuple[str, str], dict[str, Any]] = {}
    for label_dir in sorted(p for p in runs.glob("*") if p.is_dir()):
        for env_dir in sorted(p for p in label_dir.glob("*") if p.is_dir()):
            per_seed = []
            for seed_dir in sorted(env_dir.glob("seed_*")):
                file = seed_dir / "evaluations.npz"
                if file.is_file():
                    data = np.load(file)
                    per_seed.append(
                        (
                            data["timesteps"],
                            data["results"].mean(axis=1),
                            np.nanmean(data["final_speed_errors"], axis=1),
                            data["results"].shape[1],
                        )
                    )
            if not per_seed:
                continue
            common = per_seed[0][0]
            for steps, _r, _e, _n in per_seed[1:]:
                common = np.intersect1d(common, steps)
            returns = np.array([r[np.isin(s, common)] for s, r, _e, _n in per_seed])
            errors = np.array([e[np.isin(s, common)] for s, _r, e, _n in per_seed])
            config = _run_config(sorted(env_dir.glob("seed_*"))[0])
            curves[(label_dir.name, env_dir.name)] = {
                "timesteps": common,
                "returns": returns,
                "speed_errors": errors,
                "episodes": int(per_seed[0][3]),
                "env_kwargs": config.get("env_kwargs") or {},
            }
    return curves


def _run_config(seed_dir: Path) -> dict[str, Any]:
    """The run's ``config.yml`` (``{}`` without one; :class:`ConfigError` naming it if corrupt)."""
    from agents.errors import ConfigError
    from agents.io import read_yaml

    file = seed_dir / "config.yml"
    if not file.is_file():
        return {}
    config = read_yaml(file, "run configuration") or {}
    if not isinstance(config, dict):
        raise ConfigError(f"{file}: expected a mapping")
    return config


def validation_levels(
    env_id: str, episodes: int, env_kwargs: dict[str, Any] | None = None, algo: str = "scripted"
) -> dict[str, Any]:
    """Mean return and median final speed error of an untrained agent on the validation seeds.

    Args:
        env_id: Environment id.
        episodes: Validation episodes (seeds ``5000 + k``, as in training).
        env_kwargs: Environment keywords of the training runs.
        algo: ``scripted`` (default settings) or ``zero``.

    Returns:
        ``{"label", "return", "speed_error"}``.
    """
    from agents.env_factory import make_eval_env  # the environment validation runs in
    from agents.evaluation import evaluate, validation_seeds
    from agents.registry import make_agent

    env = make_eval_env(env_id, dict(env_kwargs or {}))
    try:
        result = evaluate(env, make_agent(algo, env), validation_seeds(episodes), agent_name=algo)
    finally:
        env.close()
    return {
        "label": algo,
        "return": float(np.mean(result.column("return"))),
        "speed_error": float(np.median(result.column("final_speed_error"))),
    }


def _band(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    mean = values.mean(axis=0)
    if values.shape[0] < 2:
        return mean, mean, mean
    low, high = [], []
    for column in values.T:
        ci = stratified_bootstrap_ci(column, statistic=lambda x: x.mean(axis=-1), reps=2000)
        low.append(ci.low)
        high.append(ci.high)
    return mean, np.array(low), np.array(high)


def plot_learning_curves(benchmark_dir: str | Path, out: str | Path | None = None) -> Path:
    """Plot the curves of a benchmark directory into a PNG.

    Args:
        benchmark_dir: Output directory of ``releq benchmark``.
        out: PNG path (default ``<benchmark_dir>/learning_curves.png``).

    Returns:
        The PNG path.

    Raises:
        FileNotFoundError: If the directory holds no training runs.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    benchmark_dir = Path(benchmark_dir)
    curves = load_curves(benchmark_dir)
    if not curves:
        raise FileNotFoundError(f"no training runs with evaluations.npz under {benchmark_dir}/runs")
    envs = sorted({env for _label, env in curves})
    first = {env: next(d for (_l, e), d in sorted(curves.items()) if e == env) for env in envs}
    levels, zero_levels = {}, {}
    for env in envs:
        episodes, env_kwargs = int(first[env]["episodes"]), dict(first[env]["env_kwargs"])
        levels[env] = validation_levels(env, episodes, env_kwargs, algo="scripted")
        zero_levels[env] = validation_levels(env, episodes, env_kwargs, algo="zero")
    fig, axes = plt.subplots(2, len(envs), figsize=(5.5 * len(envs), 7), squeeze=False)
    for j, env in enumerate(envs):
        top, bottom = axes[0, j], axes[1, j]
        for (label, env_id), data in sorted(curves.items()):
            if env_id != env:
                continue
            steps = data["timesteps"]
            n = data["returns"].shape[0]
            for ax, values in ((top, data["returns"]), (bottom, data["speed_errors"])):
                mean, low, high = _band(values)
                (line,) = ax.plot(steps, mean, label=f"{label} (mean of {n} seeds, 95% CI)")
                ax.fill_between(steps, low, high, color=line.get_color(), alpha=0.25)
        for found, style in ((levels, "--"), (zero_levels, ":")):
            if env not in found:
                continue
            level = found[env]
            top.axhline(
                level["return"],
                color="k",
                ls=style,
                label=f"{level['label']} (same episodes, mean {level['return']:.3g})",
            )
            bottom.axhline(
                level["speed_error"],
                color="k",
                ls=style,
                label=f"{level['label']} (same episodes, median {level['speed_error']:.2g})",
            )
        top.set_title(env)
        top.set_ylabel("validation return (raw)")
        top.set_yscale("symlog", linthresh=1.0)
        bottom.set_ylabel("final |speed - target|")
        bottom.set_yscale("log")
        bottom.set_xlabel("training timesteps")
        top.legend(fontsize=8)
        bottom.legend(fontsize=8)
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
    fig.tight_layout()
    target = Path(out) if out is not None else benchmark_dir / "learning_curves.png"
    target.parent.mkdir(parents=True, exist_ok=True)
    from agents.io import atomic_savefig

    atomic_savefig(fig, target, dpi=110)
    plt.close(fig)
    return target


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m experiments.learning_curves BENCHMARK_DIR [--out PNG]``."""
    parser = argparse.ArgumentParser(description="Plot a benchmark's learning curves.")
    parser.add_argument("benchmark_dir")
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    print(plot_learning_curves(args.benchmark_dir, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
