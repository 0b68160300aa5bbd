"""Headless rendering of an arm with matplotlib's Agg backend (no display, no GPU needed).

Draws the links as a polyline through the frame origins, a small RGB triad at every frame, the
goal or reference (and, for Contact, the surface and the measured force) in an orthographic view:
planar robots (task space without z) are drawn in their x-y plane, spatial ones in an oblique
projection. ``human=True`` opens a window with the default interactive backend where a display
exists.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from armgym.dynamics import link_frames

Array = NDArray[np.float64]

SIZE_PX = 256


class Renderer:
    """Draws env ``i`` of a task; :meth:`draw` returns an RGB array (SIZE_PX, SIZE_PX, 3) uint8."""

    def __init__(self, task: Any, human: bool = False) -> None:
        import matplotlib

        if not human:
            matplotlib.use("Agg", force=False)
        from matplotlib.figure import Figure

        self.task, self.human = task, human
        self.planar = task.model.planar
        self.reach = task.physics.reach()
        if human:
            import matplotlib.pyplot as plt

            self.fig = plt.figure(figsize=(4, 4), dpi=SIZE_PX / 4)
        else:
            from matplotlib.backends.backend_agg import FigureCanvasAgg

            self.fig = Figure(figsize=(4, 4), dpi=SIZE_PX / 4)
            FigureCanvasAgg(self.fig)
        self.ax = self.fig.add_axes((0, 0, 1, 1))

    def project(self, p: Array) -> Array:
        """(..., 3) base-frame points to (..., 2) drawing coordinates."""
        if self.planar:
            return p[..., :2]
        return np.stack([p[..., 0] - 0.5 * p[..., 1], p[..., 2] - 0.3 * p[..., 1]], axis=-1)

    def draw(self, i: int) -> NDArray[np.uint8]:
        ax, task = self.ax, self.task
        ax.clear()
        r = 1.15 * self.reach
        ax.set_xlim(-r, r)
        ax.set_ylim(-r, r)
        ax.set_aspect("equal")
        ax.axis("off")
        F = link_frames(task.model, task.physics.q[i])
        T = np.concatenate([F, (F[-1] @ task.model.tool)[None]], axis=0)
        pts = self.project(T[:, :3, 3])
        for extra in task.render_items(i):
            kind, data = extra
            if kind == "point":
                ax.plot(*self.project(data), "o", color="tab:red", ms=8, zorder=3)
            elif kind == "path":
                ax.plot(*self.project(data).T, "--", color="tab:orange", lw=1)
            elif kind == "segment":
                ax.plot(*self.project(data).T, "-", color="tab:brown", lw=3)
            elif kind == "arrow":
                start, vec = data
                a, b = self.project(start), self.project(start + vec)
                ax.annotate("", xy=b, xytext=a, arrowprops={"arrowstyle": "->", "color": "tab:purple"})
        ax.plot(pts[:, 0], pts[:, 1], "-", color="0.25", lw=4, solid_capstyle="round", zorder=2)
        ax.plot(pts[:, 0], pts[:, 1], "o", color="0.1", ms=4, zorder=2)
        axis_len = 0.08 * self.reach
        for Tk in T:
            o = self.project(Tk[:3, 3])
            for c, color in enumerate(("tab:red", "tab:green", "tab:blue")):
                e = self.project(Tk[:3, 3] + axis_len * Tk[:3, c])
                ax.plot([o[0], e[0]], [o[1], e[1]], color=color, lw=1, zorder=4)
        self.fig.canvas.draw()
        img = np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()
        if self.human:
            import matplotlib.pyplot as plt

            plt.pause(1e-3)
        return img

    def close(self) -> None:
        if self.human:
            import matplotlib.pyplot as plt

            plt.close(self.fig)
