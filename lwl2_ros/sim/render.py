"""Headless pictures (matplotlib, Agg): the robot's capsules next to the human skeleton, as still
frames or an animated GIF, and time plots of tracking error and clearance."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402

from lwl2_ros.core.collision.capsules import CapsuleModel  # noqa: E402
from lwl2_ros.core.retarget.features import heading_frames  # noqa: E402


def _span(keypoints: np.ndarray) -> float:
    """Half-width of the plot box for human keypoints (T, 7, 3): the largest hips-to-keypoint distance."""
    return float(np.nanmax(np.linalg.norm(keypoints - keypoints[:, :1], axis=2))) + 1e-3


HUMAN_BONES = ((0, 7), (1, 4), (1, 2), (2, 3), (4, 5), (5, 6))  # hips→neck, shoulders, right arm, left arm


def _human_points(kp: np.ndarray, hip_line: np.ndarray | None = None) -> np.ndarray:
    """(8, 3): the 7 keypoints plus the neck (shoulder midpoint), hips at the origin, in the human's
    heading frame (facing +x like the robot's base; from the hip line when given)."""
    heading = heading_frames(kp[None], None if hip_line is None else hip_line[None])[0]  # (3, 3)
    neck = (kp[1] + kp[4]) / 2.0
    return (np.vstack([kp, neck]) - kp[0]) @ heading


def _setup(ax, title: str, lim: float) -> None:
    ax.set_title(title, fontsize=10)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-0.4 * lim, 1.6 * lim)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=12, azim=35)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_zticks([])


def _draw_human(ax, kp: np.ndarray, hip_line: np.ndarray | None = None) -> None:
    pts = _human_points(kp, hip_line)
    for a, b in HUMAN_BONES:
        ax.plot(*pts[[a, b]].T, color="tab:orange", lw=4, solid_capstyle="round")
    ax.scatter(*pts[:7].T, color="black", s=12)


def _draw_robot(ax, caps: CapsuleModel, q: np.ndarray, widths: np.ndarray) -> None:
    seg = caps.segments(q)
    d = caps.distances(q)
    bad = {int(i) for pair in caps.pairs[d < caps.margin] for i in pair}
    for i, s in enumerate(seg):
        colour = "tab:red" if i in bad else "tab:blue"
        ax.plot(*s.T, color=colour, lw=widths[i], alpha=0.55, solid_capstyle="round")
    joi = caps.kin.joi_positions(q)
    for chain in ((0, 1, 2), (3, 4, 5)):
        ax.plot(*joi[list(chain)].T, color="black", lw=1.5)


def render_strip(path: Path, caps: CapsuleModel, commands: np.ndarray, keypoints: np.ndarray,
                 labels: list[str], hip_lines: np.ndarray | None = None) -> Path:
    """PNG: one column per instant, the human above and the robot below. hip_lines: (F, 2, 3) or None."""
    human_lim = 0.75 * _span(keypoints)
    robot_lim = 0.55 if caps.kin.spec.name != "coman" else 0.45
    widths = 2.0 + 100.0 * caps.radii
    fig = plt.figure(figsize=(2.6 * len(commands), 5.2), dpi=90)
    for k in range(len(commands)):
        ax_h = fig.add_subplot(2, len(commands), k + 1, projection="3d")
        _setup(ax_h, f"human, {labels[k]}", human_lim)
        _draw_human(ax_h, keypoints[k], None if hip_lines is None else hip_lines[k])
        ax_r = fig.add_subplot(2, len(commands), len(commands) + k + 1, projection="3d")
        _setup(ax_r, f"{caps.kin.spec.name}, {labels[k]}", robot_lim)
        _draw_robot(ax_r, caps, commands[k], widths)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def render_animation(path: Path, caps: CapsuleModel, commands: np.ndarray, keypoints: np.ndarray,
                     fps: float = 12.0, title: str = "", hip_lines: np.ndarray | None = None) -> Path:
    """GIF of the robot (capsules, red where colliding) next to the human keypoints.

    commands: (F, n) robot poses; keypoints: (F, 7, 3) human keypoints at the same instants.
    """
    human_lim = 0.75 * _span(keypoints)
    robot_lim = 0.55 if caps.kin.spec.name != "coman" else 0.45
    fig = plt.figure(figsize=(8, 4.2), dpi=80)
    ax_h = fig.add_subplot(1, 2, 1, projection="3d")
    ax_r = fig.add_subplot(1, 2, 2, projection="3d")
    widths = 2.0 + 120.0 * caps.radii

    def draw(k: int):
        ax_h.cla()
        ax_r.cla()
        _setup(ax_h, "human (mocap keypoints)", human_lim)
        _setup(ax_r, f"{caps.kin.spec.name} (commanded)", robot_lim)
        _draw_human(ax_h, keypoints[k], None if hip_lines is None else hip_lines[k])
        _draw_robot(ax_r, caps, commands[k], widths)
        fig.suptitle(f"{title}  frame {k + 1}/{len(commands)}", fontsize=10)
        return []

    anim = FuncAnimation(fig, draw, frames=len(commands), blit=False)
    path = Path(path)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path


def plot_timeseries(path: Path, t: np.ndarray, series: dict[str, np.ndarray], ylabels: dict[str, str],
                    title: str) -> Path:
    """One panel per series over time t [s]; a dashed zero line on clearance panels."""
    fig, axes = plt.subplots(len(series), 1, figsize=(8, 2.3 * len(series)), sharex=True, dpi=100)
    axes = np.atleast_1d(axes)
    for ax, (name, values) in zip(axes, series.items()):
        ax.plot(t, values, lw=1.2)
        ax.set_ylabel(ylabels.get(name, name))
        ax.grid(alpha=0.3)
        if "clearance" in name:
            ax.axhline(0.0, color="tab:red", ls="--", lw=1)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)
