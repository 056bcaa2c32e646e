"""Figures 2 and 3 of Nordkvist & Bullo, from the continuous-time reference and from the environments.

Run ``python -m experiments.figures`` (about a minute). Writes into ``--out`` (default: the
package's ``experiments/results/figures/``, :func:`experiments.data.packaged_path`):

* ``fig2_planar_reference.png`` / ``fig2_planar_env.png``: ``speed_control`` on the planar rigid
  body, ``xi_re = e3``, ``eps = 0.1``, ``rho = 2``, from rest (``(theta, x, y)(0) = 0``,
  ``g0 = g(0)``, ``xi(0) = 0``), 50 primitives (speed 0 -> 1). Left: the path of the centre of mass
  (dotted) with the body drawn as an ellipse at equidistant instants (the lateral axis magnified;
  the ellipses drawn to scale in pixels with the body's heading); below: ``(omega, v1, v2)``
  against time.
* ``fig3_satellite_reference.png`` / ``fig3_satellite_env.png``: the satellite with two thrusters,
  ``J = (1, 2, 3)``, ``xi_re = e3``, ``eps = 0.1``, ``rho = 1``, ``xi(0) = (0, 0, 0.2)``, ``g0 = g(0)``,
  50 primitives (speed 0.2 -> 0.7). Left: the angular velocity components against time; right: the
  tilt of the spin axis from the reference axis and the velocity error ``|xi - sigma_k xi_re|`` at
  the primitive boundaries (log scale).
* ``fig4_vehicle_reference.png`` / ``fig4_vehicle_env.png`` (the same figure for the third system,
  ``ReleqUnderwaterVehicle-v0``): the underwater vehicle (SE(3), default ``inertia`` and
  ``masses``), ``xi_re = e4`` (surge), ``eps = 0.1``, ``rho = 1``, ``xi(0) = 0.2 e4``,
  ``g0 = g(0)``, :data:`VEHICLE_PRIMITIVES` primitives (surge speed 0.2 -> 0.4, the default speed
  range). Left: the surge speed ``v1`` against time with the reference speeds ``sigma_k`` of the
  primitives; middle: the transverse errors (the norm of the transverse velocity
  ``|xi - v1 e4|``, of the pose error ``pose_error(g)`` of :mod:`releq_gym.mechanics.pose`, and
  ``|xi - sigma_k xi_re|`` at the primitive boundaries, log scale); right: the 3-D path of the
  body's centre with its long axis drawn at equidistant instants.

"reference" = :func:`releq_gym.control.speed_control` (adaptive ODE solver, ``rtol = 1e-11``);
"env" = the scripted :class:`agents.speed_control.SpeedControlAgent` with the same ``eps`` and
``rho`` in ``ReleqPlanarBody-v0`` / ``ReleqSatellite-v0`` (default ``steps_per_period = 64``,
midpoint sampling), configured with ``initial_speed`` / ``target_speed`` of the scenario and a
duration of 50 primitives. A summary of the errors is printed.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import releq_gym  # noqa: E402,F401
from agents.io import atomic_savefig  # noqa: E402
from agents.speed_control import SpeedControlAgent  # noqa: E402
from releq_gym.control import speed_control  # noqa: E402
from releq_gym.mechanics.pose import pose_error  # noqa: E402
from releq_gym.systems import planar_body, satellite, underwater_vehicle  # noqa: E402

N_PRIMITIVES = 50
#: Primitives of Fig. 4 (at most ``--primitives``): 0.2 -> 0.4 at ``eps = 0.1``, ``rho = 1``.
VEHICLE_PRIMITIVES = 20
EPS = 0.1


@dataclass
class Run:
    """A trajectory for plotting: dense ``t, g, xi`` and the primitive boundaries ``tb, sigma, xib``."""

    t: np.ndarray
    g: np.ndarray
    xi: np.ndarray
    tb: np.ndarray
    sigma: np.ndarray
    xib: np.ndarray
    label: str


def reference_run(system, rho: float, sigma0: float, xi0: np.ndarray, n: int) -> Run:  # noqa: ANN001
    g0 = np.eye(system.group.matrix_dim)
    result = speed_control(system, EPS, rho, n, sigma0, g0, xi0, rtol=1e-11, atol=1e-12)
    tr = result.trajectory
    return Run(tr.t, tr.g, tr.xi, result.t, result.sigma, result.xi, "continuous-time reference")


def env_run(env_id: str, rho: float, sigma0: float, n: int) -> Run:
    duration = 4 * math.pi * n
    env = gym.make(
        env_id,
        initial_speed=sigma0,
        target_speed=sigma0 + n * EPS**2 * rho,
        duration=duration,  # round(duration / dt) steps
    )
    agent = SpeedControlAgent(env, epsilon=EPS, rho=rho)
    obs, info = env.reset(seed=0)
    agent.reset(obs, info)
    ts, gs, xis = [info["t"]], [info["g"]], [info["xi"]]
    while True:
        obs, _, terminated, truncated, info = env.step(agent.act(obs, info))
        ts.append(info["t"])
        gs.append(info["g"])
        xis.append(info["xi"])
        if terminated or truncated:
            break
    agent.act(obs, info)  # the last measurement closes the last primitive
    env.close()
    p = agent.primitives
    sigma = np.array([p[0].sigma] + [q.sigma_next for q in p])
    xib = np.array([p[0].xi_start] + [q.xi_end for q in p])
    tb = 4 * math.pi * np.arange(len(sigma))
    label = f"{env_id}, scripted agent (64 steps / 2 pi)"
    max_force = float(agent.max_force)
    print(f"  {env_id}: peak |u| {agent.peak_force:.3f} (max_force {max_force:g})")
    return Run(np.array(ts), np.array(gs), np.array(xis), tb, sigma, xib, label)


def velocity_errors(run: Run, xi_re: np.ndarray) -> np.ndarray:
    return np.linalg.norm(run.xib - run.sigma[:, None] * xi_re, axis=1)


def figure2(run: Run, path: Path) -> None:
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(12, 8), gridspec_kw={"height_ratios": [1, 1.3]})
    x, y = run.g[:, 0, 2], run.g[:, 1, 2]
    # the motion is along the world y axis (xi_re = e3, the body's second axis, heading 0): plot
    # the along-track coordinate y horizontally and the lateral coordinate x vertically, magnified
    ax.plot(y, x, ":", color="k", lw=1.2, label="centre of mass")
    span = max(float(np.abs(x).max()), 1e-3)
    ax.set_xlim(y.min() - 0.03 * np.ptp(y), y.max() + 0.03 * np.ptp(y))
    ax.set_ylim(-3.0 * span, 3.0 * span)
    fig.canvas.draw()
    box = ax.get_window_extent()
    per_px_h = np.diff(ax.get_xlim())[0] / box.width
    per_px_v = np.diff(ax.get_ylim())[0] / box.height
    phi = np.linspace(0.0, 2.0 * math.pi, 60)
    for k in np.linspace(0, len(run.t) - 1, 15).astype(int):
        theta = math.atan2(run.g[k, 1, 0], run.g[k, 0, 0])
        # body ellipse in pixels: long semi-axis (14 px) along the body's second axis, whose world
        # direction (-sin th, cos th) is (cos th, -sin th) in the plot's (y, x) axes
        along = 14.0 * np.cos(phi)
        across = 6.0 * np.sin(phi)
        h = along * math.cos(theta) + across * math.sin(theta)
        v = -along * math.sin(theta) + across * math.cos(theta)
        ax.fill(y[k] + h * per_px_h, x[k] + v * per_px_v, color="tab:blue", alpha=0.35)
    ax.set_xlabel("y (along xi_re)")
    ax.set_ylabel("x (lateral, magnified)")
    ax.set_title(
        "centre-of-mass path (dotted) and the body at 15 equidistant instants (drawn to scale in pixels)"
    )
    for i, name in enumerate(("omega", "v1", "v2")):
        bx.plot(run.t, run.xi[:, i], lw=1.0, label=name)
    bx.set_xlabel("t")
    bx.set_title("body velocity (omega, v1, v2)")
    bx.legend()
    fig.suptitle(f"Fig. 2: planar body, eps = 0.1, rho = 2, from rest -- {run.label}")
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)


def figure3(run: Run, path: Path, xi_re: np.ndarray) -> None:
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8))
    for i, name in enumerate(("omega1", "omega2", "omega3")):
        ax.plot(run.t, run.xi[:, i], lw=1.0, label=name)
    ax.plot(run.tb, run.sigma, "k.", ms=3, label="sigma_k (reference speed)")
    ax.set_xlabel("t")
    ax.set_title("angular velocity")
    ax.legend()
    axis = run.g[:, :, 2]  # body e3 in the inertial frame; the reference axis is e3 (g0 = id)
    tilt = np.arccos(np.clip(axis[:, 2], -1.0, 1.0))
    bx.semilogy(run.t, np.maximum(tilt, 1e-7), lw=0.8, label="tilt of the spin axis (rad)")
    bx.semilogy(
        run.tb[1:],
        velocity_errors(run, xi_re)[1:],
        "o",
        ms=3,
        label="|xi - sigma_k xi_re| after each primitive",
    )
    bx.set_xlabel("t")
    bx.set_title("transverse errors")
    bx.legend()
    fig.suptitle(
        f"Fig. 3: satellite J = (1, 2, 3), eps = 0.1, rho = 1, xi(0) = (0, 0, 0.2) -- {run.label}"
    )
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)


def figure4(run: Run, path: Path, system) -> None:  # noqa: ANN001
    xi_re = system.xi_re
    fig = plt.figure(figsize=(15, 4.8))
    ax = fig.add_subplot(1, 3, 1)
    speed = run.xi @ np.linalg.inv(system.basis)[-1]
    ax.plot(run.t, speed, lw=1.0, label="surge speed v1 (along xi_re)")
    ax.plot(run.tb, run.sigma, "k.", ms=4, label="sigma_k (reference speed)")
    ax.set_xlabel("t")
    ax.set_title("speed along xi_re")
    ax.legend()
    bx = fig.add_subplot(1, 3, 2)
    transverse = np.linalg.norm(run.xi - speed[:, None] * xi_re, axis=1)
    pose = np.array([np.linalg.norm(pose_error(system.group, xi_re, g)) for g in run.g])
    bx.semilogy(run.t, np.maximum(transverse, 1e-9), lw=0.8, label="|xi - v1 e4| (transverse)")
    bx.semilogy(run.t, np.maximum(pose, 1e-9), lw=0.8, label="|pose error| (attitude, offset)")
    bx.semilogy(
        run.tb[1:],
        np.maximum(velocity_errors(run, xi_re)[1:], 1e-12),
        "o",
        ms=3,
        label="|xi - sigma_k xi_re| after each primitive",
    )
    bx.set_xlabel("t")
    bx.set_title("transverse errors")
    bx.legend(fontsize=8)
    cx = fig.add_subplot(1, 3, 3, projection="3d")
    p = run.g[:, :3, 3]
    cx.plot(p[:, 0], p[:, 1], p[:, 2], ":", color="k", lw=1.0, label="centre")
    size = 0.03 * max(float(np.ptp(p[:, 0])), 1.0)
    for k in np.linspace(0, len(run.t) - 1, 12).astype(int):
        tip = p[k] + size * run.g[k, :3, 0]
        cx.plot([p[k, 0], tip[0]], [p[k, 1], tip[1]], [p[k, 2], tip[2]], color="tab:red", lw=2)
    cx.set_xlabel("x (along xi_re)")
    cx.set_ylabel("y")
    cx.set_zlabel("z")
    cx.set_title("3-D path and the long axis")
    fig.suptitle(f"Fig. 4: underwater vehicle, eps = 0.1, rho = 1, xi(0) = 0.2 e4 -- {run.label}")
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--primitives", type=int, default=N_PRIMITIVES)
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default: experiments/results/figures)",
    )
    args = parser.parse_args(argv)
    if args.out is None:
        from experiments.data import packaged_path

        args.out = packaged_path("results", "figures")
    args.out.mkdir(parents=True, exist_ok=True)
    n = args.primitives

    planar = planar_body()
    print("Fig. 2 (planar body):")
    for run, name in (
        (reference_run(planar, 2.0, 0.0, np.zeros(3), n), "fig2_planar_reference.png"),
        (env_run("ReleqPlanarBody-v0", 2.0, 0.0, n), "fig2_planar_env.png"),
    ):
        figure2(run, args.out / name)
        e = velocity_errors(run, planar.xi_re)[1:]
        print(
            f"  {run.label}: final speed {planar.speed(run.xib[-1]):.6f} (sigma {run.sigma[-1]:.4f}); "
            f"velocity error per primitive: first {e[0]:.2e}, max over 2..{n} {e[1:].max():.2e} -> {name}"
        )

    sat = satellite((1.0, 2.0, 3.0))
    print("Fig. 3 (satellite):")
    xi0 = np.array([0.0, 0.0, 0.2])
    for run, name in (
        (reference_run(sat, 1.0, 0.2, xi0, n), "fig3_satellite_reference.png"),
        (env_run("ReleqSatellite-v0", 1.0, 0.2, n), "fig3_satellite_env.png"),
    ):
        figure3(run, args.out / name, sat.xi_re)
        e = velocity_errors(run, sat.xi_re)[1:]
        print(
            f"  {run.label}: final speed {sat.speed(run.xib[-1]):.6f} (sigma {run.sigma[-1]:.4f}); "
            f"velocity error per primitive: first {e[0]:.2e}, max {e.max():.2e} -> {name}"
        )

    vehicle = underwater_vehicle()
    nv = min(n, VEHICLE_PRIMITIVES)
    print("Fig. 4 (underwater vehicle):")
    for run, name in (
        (reference_run(vehicle, 1.0, 0.2, 0.2 * vehicle.xi_re, nv), "fig4_vehicle_reference.png"),
        (env_run("ReleqUnderwaterVehicle-v0", 1.0, 0.2, nv), "fig4_vehicle_env.png"),
    ):
        figure4(run, args.out / name, vehicle)
        e = velocity_errors(run, vehicle.xi_re)[1:]
        print(
            f"  {run.label}: final speed {vehicle.speed(run.xib[-1]):.6f} "
            f"(sigma {run.sigma[-1]:.4f}); velocity error per primitive: first {e[0]:.2e}, "
            f"max {e.max():.2e} -> {name}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
