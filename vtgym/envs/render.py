"""Rendering: side view of the vehicle on the track (displacements exaggerated), for a
model with lateral DOFs also an end view (lateral displacement and roll), and scrolling
traces of the car-body acceleration and the wheel-rail forces. It reads the model through
its declared names (vehicle DOFs, channels), never by index."""

from __future__ import annotations

import numpy as np

EXAGGERATION = 100.0
TRACE_S = 2.0


class Renderer:
    """Draws run ``b`` of a core into an RGB array (matplotlib, off screen) or a window."""

    def __init__(self, core, b: int, human: bool = False):
        import matplotlib

        if not human:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        self.plt = plt
        self.core, self.b, self.human = core, b, human
        self._drawn_t = None  # the run's time at the last picture (frame)
        self._picture = None
        n = int(TRACE_S / core.control_dt)
        self.t = np.full(n, np.nan)
        self.acc = np.full(n, np.nan)
        layout = core.model.channels
        self._acc = layout.index("carbody_acc")
        self._force = layout.indices("wheel_rail_force")
        self._rail = layout.indices("rail_disp")
        self._dof = {name: i for i, name in enumerate(core.model.vehicle_dof_names)}
        # the spatial model (it has lateral DOFs) counts z down +, the vertical one up +
        self.lateral = "carbody_y" in self._dof
        self._z_up = -1.0 if self.lateral else 1.0
        self._lat = layout.index("carbody_lateral_acc", 0) if self.lateral else None
        self.acc_lat = np.full(n, np.nan)
        self.P = np.full((n, len(self._force)), np.nan)
        if self.lateral:
            self.fig = plt.figure(figsize=(10, 6))
            grid = self.fig.add_gridspec(3, 3, height_ratios=[2, 1, 1])
            self.ax_v = self.fig.add_subplot(grid[0, :2])
            self.ax_e = self.fig.add_subplot(grid[0, 2])
            self.ax_a = self.fig.add_subplot(grid[1, :])
            self.ax_p = self.fig.add_subplot(grid[2, :])
        else:
            self.fig, (self.ax_v, self.ax_a, self.ax_p) = plt.subplots(
                3, 1, figsize=(8, 6), gridspec_kw={"height_ratios": [2, 1, 1]})
        if human:
            plt.ion()
            self.fig.show()

    def record(self):
        """Append the run's current signals to the scrolling traces."""
        m, b = self.core.model, self.b
        self.t = np.roll(self.t, -1)
        self.acc = np.roll(self.acc, -1)
        self.P = np.roll(self.P, -1, axis=0)
        self.acc_lat = np.roll(self.acc_lat, -1)
        self.t[-1] = m.t[b]
        self.acc[-1] = m.last[b, self._acc]
        if self.lateral:
            self.acc_lat[-1] = m.last[b, self._lat]
        self.P[-1] = m.last[b, self._force] / 1e3

    def frame(self, min_interval_s: float = 0.0):
        """:meth:`draw`, or the last picture again while the run's simulated time is less
        than ``min_interval_s`` past it (to half a control step) and has not gone back (a
        reset): pictures at a fixed rate in simulated time, whatever the rate of calls."""
        t = float(self.core.model.t[self.b])
        last = self._drawn_t
        if (last is not None and last <= t
                and t - last < min_interval_s - 0.5 * self.core.control_dt):
            return self._picture
        self._picture = self.draw()
        self._drawn_t = t
        return self._picture

    def draw(self):
        if not np.isfinite(self.t[-1]) or self.t[-1] != self.core.model.t[self.b]:
            self.record()
        core, b = self.core, self.b
        m = core.model
        veh = core.scenario.vehicle
        lc, lt = veh.half_bogie_spacing_m, veh.half_wheelbase_m
        # from the static state, exaggerated; vertical DOFs in user signs (up +)
        disp = (m.privileged_state([b])[0][0] - core._static_X[b]) * EXAGGERATION
        up = disp.copy()
        for name, i in self._dof.items():
            if name.endswith("_z"):
                up[i] *= self._z_up
        dof = self._dof
        ax = self.ax_v
        ax.clear()
        ax.set_xlim(-lc - lt - 2, lc + lt + 2)
        ax.set_ylim(-0.5, 4.5)
        ax.set_axis_off()
        ax.set_title(f"t = {m.t[b]:.2f} s, x = {m.x_lead[b]:.1f} m, "
                     f"{m.speed[b] * 3.6:.0f} km/h (displacements x{EXAGGERATION:.0f})",
                     fontsize=9)
        xs = lc + lt - m.wheel_offsets
        rail = m.last[b, self._rail] * EXAGGERATION
        if rail.size != xs.size:  # left and right rails: their mean under each wheelset
            rail = rail.reshape(xs.size, -1).mean(axis=1)
        ax.plot(xs, rail, color="0.4", lw=2)
        ax.axhline(0, color="0.7", lw=1)
        for i, x in enumerate(xs):
            ax.add_patch(self.plt.Circle((x, 0.45 + up[dof[f"wheelset{i + 1}_z"]]), 0.45,
                                         color="0.2"))
        for j, xc in enumerate((lc, -lc)):
            z = 1.25 + up[dof[f"bogie{j + 1}_z"]]
            ax.add_patch(self.plt.Rectangle((xc - lt - 0.5, z - 0.15), 2 * (lt + 0.5), 0.3,
                                            color="tab:blue"))
        zc, pitch = up[dof["carbody_z"]], up[dof["carbody_pitch"]]  # pitch: nose up +
        xx = np.array([-lc - 2.5, lc + 2.5])
        ax.fill_between(xx, 2.0 + zc + xx * pitch, 3.8 + zc + xx * pitch, color="tab:red",
                        alpha=0.8)
        if self.lateral:
            self._draw_end_view(disp, up)
        self.ax_a.clear()
        self.ax_a.plot(self.t, self.acc, lw=0.8, label="vertical")
        if self.lateral:
            self.ax_a.plot(self.t, self.acc_lat, lw=0.8, label="lateral")
            self.ax_a.legend(fontsize=7, loc="upper left")
        self.ax_a.set_ylabel("car body [m/s²]", fontsize=8)
        self.ax_p.clear()
        self.ax_p.plot(self.t, self.P, lw=0.6)
        self.ax_p.set_ylabel("P [kN]", fontsize=8)
        self.ax_p.set_xlabel("t [s]", fontsize=8)
        self.fig.tight_layout()
        if self.human:
            self.fig.canvas.draw_idle()
            self.plt.pause(0.001)
            return None
        self.fig.canvas.draw()
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

    def _draw_end_view(self, disp, up):
        """Looking forward along the track: car body, front bogie and leading wheelset,
        lateral displacement (right +) and roll (right side down +), exaggerated."""
        ax, dof = self.ax_e, self._dof
        ax.clear()
        ax.set_xlim(-2.5, 2.5)
        ax.set_ylim(-0.5, 4.5)
        ax.set_aspect("equal")
        ax.set_axis_off()
        ax.set_title("end view (front)", fontsize=9)
        ax.plot([-0.75, 0.75], [0.0, 0.0], "s", color="0.4")  # the rails
        for body, half_w, z0, h, colour in (("wheelset1", 0.75, 0.45, 0.12, "0.2"),
                                             ("bogie1", 1.1, 1.25, 0.3, "tab:blue"),
                                             ("carbody", 1.6, 2.9, 1.8, "tab:red")):
            y, z = disp[dof[f"{body}_y"]], up[dof[f"{body}_z"]]
            roll = disp[dof[f"{body}_roll"]]
            cx, cy = y, z0 + z
            corners = np.array([[-half_w, -h / 2], [half_w, -h / 2], [half_w, h / 2],
                                [-half_w, h / 2]])
            c, s_ = np.cos(roll), np.sin(roll)  # right side down: clockwise on screen
            rot = corners @ np.array([[c, -s_], [s_, c]])
            ax.add_patch(self.plt.Polygon(rot + [cx, cy], color=colour, alpha=0.85))

    def close(self):
        self.plt.close(self.fig)


def render_side_view(core, b: int) -> np.ndarray:
    """One RGB frame of run b (for the vector env)."""
    r = Renderer(core, b)
    img = r.draw()
    r.close()
    return img
