"""Mode shapes in 3-D: the body as a box, its mounts with their axes, displaced in a mode.

ENGSIM animated the modes so an engineer sees which mounts deflect most; here the mounts
are also coloured by their share of the mode's mount forces.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from mountopt.plotting.style import AXIS_COLORS, plain, pyplot

__all__ = ["animate_mode", "body_box", "mode_motion", "plot_mode", "save_animation"]

_FACES = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
#: The largest displacement drawn, as a fraction of the body's largest dimension.
DISPLAY_AMPLITUDE = 0.15


def body_box(system: Any) -> np.ndarray:
    """Box half-sizes (m): the body's ``dimensions``, else the uniform box with its inertia.

    For a uniform box ``J_xx = m (b^2 + c^2) / 12`` etc., so
    ``a^2 = 6 (J_yy + J_zz - J_xx) / m`` (diagonal of ``J``; products of inertia ignored).

    Examples
    --------
    >>> from mountopt import load_problem
    >>> body_box(load_problem("symmetric_table")).tolist()
    [0.5, 0.35, 0.25]
    """
    body = system.body
    if body.dimensions is not None:
        return np.asarray(body.dimensions) / 2
    j = np.diag(body.inertia_matrix)
    sq = 6.0 * np.array([j[1] + j[2] - j[0], j[0] + j[2] - j[1], j[0] + j[1] - j[2]]) / body.mass
    full = np.sqrt(np.clip(sq, 1e-6, None))
    return full / 2


def _corners(system: Any) -> np.ndarray:
    half = body_box(system)
    cg = np.asarray(system.body.cg)
    signs = np.array(
        [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float
    )
    return cg + signs * half


def mode_motion(system: Any, mode: int) -> tuple[np.ndarray, float, Any]:
    """The mode's 6-vector scaled for display, its frequency and the analysis."""
    from mountopt.analysis.modal import analyze

    result = analyze(system)
    if not 1 <= mode <= 6:
        from mountopt.errors import DesignError, Keyword

        raise DesignError(Keyword("mode"), f" must be 1..6, got {mode}")
    u = result.mode_shapes[mode].to_numpy()
    pts = np.vstack([_corners(system), system.positions])
    disp = _displace(system, pts, u) - pts
    size = float(np.ptp(_corners(system), axis=0).max())
    scale = DISPLAY_AMPLITUDE * size / max(float(np.linalg.norm(disp, axis=1).max()), 1e-12)
    return u * scale, float(result.frequencies_hz[mode]), result


def _displace(system: Any, points: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Points moved by the small rigid motion ``u`` (translation of the C.G., rotation)."""
    r = points - np.asarray(system.body.cg)
    return points + u[:3] + np.cross(u[3:], r)


def _draw(
    ax: Any, system: Any, u: np.ndarray, share: np.ndarray, *, cmap: Any, ghost: bool = True
) -> list[Any]:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from mountopt.model.assembly import rotation_matrix

    corners = _corners(system)
    artists = []
    if ghost:
        ax.add_collection3d(
            Poly3DCollection(
                [corners[list(f)] for f in _FACES],
                facecolor="none",
                edgecolor="0.45",
                linewidths=0.8,
                linestyles="--",
            )
        )
    moved = _displace(system, corners, u)
    box = Poly3DCollection(
        [moved[list(f)] for f in _FACES],
        facecolor="#9ecae1",
        edgecolor="#08519c",
        alpha=0.25,
        linewidths=0.8,
    )
    ax.add_collection3d(box)
    artists.append(box)
    mounts = _displace(system, system.positions, u)
    size = float(np.ptp(corners, axis=0).max())
    length = 0.22 * size
    for i, m in enumerate(system.mounts):
        rot = rotation_matrix(np.asarray(m.orientation))
        rot_moved = rot + np.cross(u[3:], rot.T).T  # axes turn with the body
        for k in range(3):
            a = rot_moved[:, k] * length
            artists.append(
                ax.quiver(
                    *mounts[i], *a, color=AXIS_COLORS[k], linewidth=1.2, arrow_length_ratio=0.25
                )
            )
    sc = ax.scatter(
        *mounts.T,
        s=55,
        c=share,
        cmap=cmap,
        vmin=0,
        vmax=100.0,  # one colour scale for every mode and design: plots compare
        edgecolors="k",
        depthshade=False,
        zorder=5,
    )
    artists.append(sc)
    for i, m in enumerate(system.mounts):
        where = mounts[i] + [0, 0, 0.07 * size]
        artists.append(ax.text(*where, f"mount {plain(m.name)}", fontsize=8, ha="center"))
    return artists


def _frame_axes(ax: Any, system: Any) -> None:
    pts = np.vstack([_corners(system), system.positions])
    centre = pts.mean(axis=0)
    half = 0.65 * float(np.ptp(pts, axis=0).max())
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    from matplotlib.ticker import MaxNLocator

    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):  # few ticks: in 3-D they crowd together
        axis.set_major_locator(MaxNLocator(nbins=4))
    ax.tick_params(labelsize=7)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")


def _legend(ax: Any) -> None:
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=c, lw=2, label=f"mount {n} axis")
        for c, n in zip(AXIS_COLORS, ("compression", "lateral", "fore/aft"), strict=True)
    ]
    handles.append(Line2D([], [], color="0.45", ls="--", label="body at rest"))
    ax.legend(handles=handles, loc="upper left", fontsize=7, frameon=False)


def plot_mode(system: Any, mode: int, ax: Any = None, *, cmap: str = "OrRd") -> Any:
    """3-D view of the body and mounts displaced in ``mode`` (1-6), mounts coloured by their
    share (%) of the mode's mount forces. Returns the 3-D axes."""
    plt = pyplot()
    if ax is None:
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
    u, f, result = mode_motion(system, mode)
    share = result.mount_force_share[mode].to_numpy()
    _draw(ax, system, u, share, cmap=plt.get_cmap(cmap))
    _frame_axes(ax, system)
    _legend(ax)
    dom = result.dominant_dof.loc[mode]
    ax.set_title(
        f"{plain(system.name)}: mode {mode}, {f:.2f} Hz, {dom['name']} "
        f"{dom['energy_share_pct']:.0f} %",
        fontsize=10,
    )
    # the caption below the axes, wrapped: a long title is clipped by the 3-D axes' frame
    ax.text2D(
        0.5,
        -0.06,
        f"largest displacement drawn as {100 * DISPLAY_AMPLITUDE:.0f} % of the body's size;\n"
        "mounts coloured by their share of the mode's mount force",
        transform=ax.transAxes,
        ha="center",
        va="top",
        fontsize=8,
    )
    mappable = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, 100))
    cbar = ax.figure.colorbar(mappable, ax=ax, shrink=0.6, pad=0.1)
    cbar.set_label("share of the mode's mount force (%)")
    return ax


def animate_mode(
    system: Any, mode: int, *, frames: int = 24, interval_ms: int = 60, cmap: str = "OrRd"
) -> Any:
    """A :class:`matplotlib.animation.FuncAnimation` of one period of ``mode``.

    In a notebook, ``IPython.display.HTML(anim.to_jshtml())`` shows it inline;
    :func:`save_animation` writes ``.gif`` or ``.html``.
    """
    from matplotlib import animation

    plt = pyplot()
    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    u, f, result = mode_motion(system, mode)
    share = result.mount_force_share[mode].to_numpy()
    dom = result.dominant_dof.loc[mode]
    _frame_axes(ax, system)
    _legend(ax)
    ax.set_title(f"{plain(system.name)}: mode {mode}, {f:.2f} Hz, {dom['name']}", fontsize=9)
    state: dict[str, list[Any]] = {"artists": []}

    def update(k: int) -> list[Any]:
        for art in state["artists"]:
            art.remove()
        state["artists"] = _draw(
            ax,
            system,
            u * math.sin(2 * math.pi * k / frames),
            share,
            cmap=plt.get_cmap(cmap),
            ghost=(k == 0),
        )
        return state["artists"]

    anim = animation.FuncAnimation(fig, update, frames=frames, interval=interval_ms, blit=False)
    return anim


def save_animation(anim: Any, path: str | Path, *, overwrite: bool = False, fps: int = 15) -> Path:
    """Write an animation as ``.gif`` (Pillow) or ``.html`` (self-contained JavaScript)."""
    from mountopt.io.atomic import atomic_path, write_text_atomic

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".html":
        write_text_atomic(path, anim.to_jshtml(fps=fps), overwrite=overwrite)
    elif suffix == ".gif":
        from matplotlib.animation import PillowWriter

        with atomic_path(path, overwrite=overwrite) as tmp:  # unpredictable name, then rename
            anim.save(tmp, writer=PillowWriter(fps=fps))
    else:
        from mountopt.errors import DesignError

        raise DesignError(
            f"{path}: animations are written as .gif or .html, not {suffix or 'no suffix'}"
        )
    return path
