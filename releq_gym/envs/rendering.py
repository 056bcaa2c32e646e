"""Rendering with matplotlib: the planar body as an ellipse with the path of its centre of mass
(as in the paper's Fig. 2), the satellite as its body axes with the trace of its spin axis, the
underwater vehicle (SE(3)) as its body axes at its position in a 3-D view with its path and the
reference line. :data:`RENDERERS` maps ``group.kernel_code`` to the renderer a generic
``ReleqEnv(system)`` of that group uses.

``"rgb_array"`` draws on an off-screen Agg canvas (no display, no pyplot) and returns an
``(H, W, 3)`` uint8 array. ``"human"`` opens a pyplot window when matplotlib's backend is
interactive (updated at every step, paced by ``metadata["render_fps"]``); on a headless machine
(non-interactive backend such as Agg) it shows and draws nothing, silently, so that Gymnasium's
``check_env`` passes without warnings. Matplotlib is imported lazily (extra ``releq_gym[render]``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

HISTORY = 4096  # points of the path / spin-axis trace kept for drawing
SIZE_INCHES, DPI = 4.0, 100  # 400 x 400 pixels


def _interactive_backend() -> bool:
    import matplotlib

    backend = matplotlib.get_backend().lower()
    try:
        from matplotlib.backends import BackendFilter, backend_registry

        interactive = {b.lower() for b in backend_registry.list_builtin(BackendFilter.INTERACTIVE)}
    except ImportError:  # matplotlib < 3.9
        from matplotlib import rcsetup

        interactive = {b.lower() for b in rcsetup.interactive_bk}  # type: ignore[attr-defined]
    return backend in interactive


class _Renderer:
    def __init__(self, render_mode: str, fps: int) -> None:
        try:
            import matplotlib  # noqa: F401
        except ImportError as error:  # pragma: no cover - matplotlib is an optional extra
            raise ImportError(
                "rendering needs matplotlib: pip install 'releq_gym[render]'"
            ) from error
        self.render_mode = render_mode
        self.fps = fps
        self.points: list[tuple[float, ...]] = []
        self._fig: Any = None
        self._canvas: Any = None
        self._window = False
        self._interactive = render_mode == "human" and _interactive_backend()

    # ---------------------------------------------------------------- figure management
    def _figure(self) -> Any:
        if self._fig is None:
            if self._interactive:
                import matplotlib.pyplot as plt

                self._fig = plt.figure(figsize=(SIZE_INCHES, SIZE_INCHES), dpi=DPI)
                self._window = True
            else:
                from matplotlib.backends.backend_agg import FigureCanvasAgg
                from matplotlib.figure import Figure

                self._fig = Figure(figsize=(SIZE_INCHES, SIZE_INCHES), dpi=DPI)
                self._canvas = FigureCanvasAgg(self._fig)
        return self._fig

    def reset(self, g: np.ndarray, g_ref: np.ndarray) -> None:
        self.points = [self._point(g)]

    def record(self, g: np.ndarray) -> None:
        self.points.append(self._point(g))
        if len(self.points) > HISTORY:
            del self.points[: len(self.points) - HISTORY]

    def render(self, g: np.ndarray, g_ref: np.ndarray, t: float) -> np.ndarray | None:
        if self.render_mode == "human" and not self._interactive:
            return None  # headless: nothing could be shown, so nothing is drawn
        fig = self._figure()
        fig.clear()
        self._draw(fig, g, g_ref, t)
        if self._window:
            import matplotlib.pyplot as plt

            fig.canvas.draw_idle()
            plt.pause(1.0 / self.fps)
            if self.render_mode == "rgb_array":  # pragma: no cover - window only in human mode
                return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
            return None
        self._canvas.draw()
        if self.render_mode == "rgb_array":
            return np.asarray(self._canvas.buffer_rgba())[..., :3].copy()
        return None

    def close(self) -> None:
        if self._window:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
        self._fig = self._canvas = None
        self._window = False

    # ---------------------------------------------------------------- per system
    def _point(self, g: np.ndarray) -> tuple[float, ...]:
        raise NotImplementedError

    def _draw(self, fig: Any, g: np.ndarray, g_ref: np.ndarray, t: float) -> None:
        raise NotImplementedError


class PlanarRenderer(_Renderer):
    """Top view: the body as an ellipse elongated along its second axis (the direction of
    ``xi_re = e3``), the dotted path of its centre of mass and the reference line."""

    def __init__(self, render_mode: str, fps: int, arm: float = 1.0) -> None:
        super().__init__(render_mode, fps)
        self.size = max(float(arm), 0.2)

    def _point(self, g: np.ndarray) -> tuple[float, ...]:
        return float(g[0, 2]), float(g[1, 2]), math.degrees(math.atan2(g[1, 0], g[0, 0]))

    def _draw(self, fig: Any, g: np.ndarray, g_ref: np.ndarray, t: float) -> None:
        from matplotlib.patches import Ellipse

        ax = fig.add_axes((0.08, 0.08, 0.88, 0.86))
        poses = np.array(self.points) if self.points else np.zeros((1, 3))
        finite = np.all(np.isfinite(poses), axis=1)
        poses = poses[finite] if finite.any() else np.zeros((1, 3))
        path = poses[:, :2]
        x, y = float(g[0, 2]), float(g[1, 2])
        if not (math.isfinite(x) and math.isfinite(y)):
            x, y = path[-1]
        heading = math.degrees(math.atan2(g[1, 0], g[0, 0])) if np.all(np.isfinite(g)) else 0.0
        lo = np.minimum(path.min(axis=0), [x, y]) - 1.5 * self.size
        hi = np.maximum(path.max(axis=0), [x, y]) + 1.5 * self.size
        centre, half = (lo + hi) / 2.0, float(max((hi - lo).max() / 2.0, 2.0 * self.size))
        # reference line {g_ref exp(s e3)}: through g_ref's position along its second axis
        p0, d = g_ref[:2, 2], g_ref[:2, 1]
        s = np.array([-4.0 * half, 4.0 * half]) + float(d @ (centre - p0))
        ax.plot(
            p0[0] + s * d[0], p0[1] + s * d[1], color="0.75", lw=1.0, ls="--", label="reference"
        )
        ax.plot(path[:, 0], path[:, 1], ":", color="tab:blue", lw=1.2, label="centre of mass")
        # earlier poses at equidistant times, as in the paper's Fig. 2
        for px, py, angle in poses[:: max(1, len(poses) // 10)][:-1]:
            ax.add_patch(Ellipse((px, py), 0.6 * self.size, 1.2 * self.size, angle=angle, fc="none",
                                 ec="0.5", lw=0.8))  # fmt: skip
        ax.add_patch(
            Ellipse((x, y), 0.6 * self.size, 1.2 * self.size, angle=heading, fc="tab:orange",
                    ec="k", alpha=0.8)
        )  # fmt: skip
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_aspect("equal")
        ax.set_title(f"planar body, t = {t:.2f}", fontsize=9)
        ax.tick_params(labelsize=7)
        ax.legend(loc="upper left", fontsize=7)


class SatelliteRenderer(_Renderer):
    """3-D view in the spatial frame: the body axes (columns of ``R``), the trace of the spin axis
    ``R e3`` on the unit sphere and the reference spin axis ``R_ref e3`` (dashed)."""

    def _point(self, g: np.ndarray) -> tuple[float, ...]:
        return float(g[0, 2]), float(g[1, 2]), float(g[2, 2])

    def _draw(self, fig: Any, g: np.ndarray, g_ref: np.ndarray, t: float) -> None:
        ax = fig.add_subplot(projection="3d")
        R = g if np.all(np.isfinite(g)) else np.eye(3)
        for k, colour in enumerate(("tab:red", "tab:green", "tab:blue")):
            ax.plot([0, R[0, k]], [0, R[1, k]], [0, R[2, k]], color=colour, lw=2.5,
                    label=f"body e{k + 1}")  # fmt: skip
        trace = np.array(self.points) if self.points else np.zeros((1, 3))
        trace = trace[np.all(np.isfinite(trace), axis=1)]
        if len(trace):
            ax.plot(trace[:, 0], trace[:, 1], trace[:, 2], color="tab:purple", lw=1.0,
                    label="spin axis trace")  # fmt: skip
        r = g_ref[:, 2]
        ax.plot(
            [0, r[0]], [0, r[1]], [0, r[2]], color="0.4", ls="--", lw=1.0, label="reference axis"
        )
        for setter in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
            setter(-1.0, 1.0)
        ax.set_box_aspect((1, 1, 1))
        ax.set_title(f"satellite, t = {t:.2f}", fontsize=9)
        ax.tick_params(labelsize=6)
        ax.legend(loc="upper left", fontsize=6)


class VehicleRenderer(_Renderer):
    """3-D view of an SE(3) body: its axes (columns of ``R``) drawn at its position ``p`` (the
    first, ``xi_re``'s direction, longest), the path of ``p`` and the reference line
    ``{g_ref exp(s e4)}`` through ``p_ref`` along ``R_ref e1`` (dashed)."""

    def _point(self, g: np.ndarray) -> tuple[float, ...]:
        return float(g[0, 3]), float(g[1, 3]), float(g[2, 3])

    def _draw(self, fig: Any, g: np.ndarray, g_ref: np.ndarray, t: float) -> None:
        ax = fig.add_subplot(projection="3d")
        finite = bool(np.all(np.isfinite(g)))
        path = np.array(self.points) if self.points else np.zeros((1, 3))
        path = path[np.all(np.isfinite(path), axis=1)]
        if not len(path):
            path = np.zeros((1, 3))
        R = g[:3, :3] if finite else np.eye(3)
        p = g[:3, 3] if finite else path[-1]
        lo, hi = np.minimum(path.min(axis=0), p), np.maximum(path.max(axis=0), p)
        centre, half = (lo + hi) / 2.0, float(max((hi - lo).max() / 2.0 + 0.5, 1.0))
        size = 0.4 * half
        for k, (colour, length) in enumerate(
            (("tab:red", 1.0), ("tab:green", 0.5), ("tab:blue", 0.5))
        ):
            tip = p + size * length * R[:, k]
            ax.plot([p[0], tip[0]], [p[1], tip[1]], [p[2], tip[2]], color=colour, lw=2.5,
                    label=f"body e{k + 1}")  # fmt: skip
        ax.plot(path[:, 0], path[:, 1], path[:, 2], ":", color="tab:purple", lw=1.2, label="path")
        p0, d = g_ref[:3, 3], g_ref[:3, 0]
        s = np.array([-2.0 * half, 2.0 * half]) + float(d @ (centre - p0))
        line = p0[:, None] + d[:, None] * s[None, :]
        ax.plot(line[0], line[1], line[2], color="0.5", ls="--", lw=1.0, label="reference")
        for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
            setter(c - half, c + half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_title(f"underwater vehicle, t = {t:.2f}", fontsize=9)
        ax.tick_params(labelsize=6)
        ax.legend(loc="upper left", fontsize=6)


#: ``group.kernel_code`` -> renderer class of a generic ``ReleqEnv(system)`` (SO(3), SE(2), SE(3)).
RENDERERS: dict[int, type[_Renderer]] = {
    0: SatelliteRenderer,
    1: PlanarRenderer,
    2: VehicleRenderer,
}
