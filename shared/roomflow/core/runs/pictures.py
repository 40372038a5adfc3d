"""Pictures for the run report: a capture frame, and the cloud with fitted objects from above."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from roomflow.core.contracts.scene import Scene


def top_view_png(cloud: np.ndarray | None, scene: Scene | None, path: Path, max_points: int = 150_000) -> Path:
    """Plan view (x right, y up, metres): cloud points between 5 cm and 2 m (no floor or ceiling)
    coloured by RGB, objects as footprints with a line to their front, vents dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon, Rectangle

    figure, axes = plt.subplots(figsize=(7, 7), dpi=110)
    if cloud is not None and len(cloud):
        rng = np.random.default_rng(0)
        chosen = rng.choice(len(cloud), size=min(max_points, len(cloud)), replace=False)
        sample = np.asarray(cloud[np.sort(chosen)])
        ceiling = scene.shell.size[2] if scene else np.inf
        furniture_band = (sample["z"] > 0.05) & (sample["z"] < min(2.0, ceiling - 0.1))  # no floor, no ceiling
        sample = sample[furniture_band]
        colours = np.stack([sample["r"], sample["g"], sample["b"]], axis=1) / 255.0
        axes.scatter(sample["x"], sample["y"], s=1.0, c=colours, linewidths=0, alpha=0.7)
    if scene is not None:
        lx, ly, _ = scene.shell.size
        axes.add_patch(Rectangle((0, 0), lx, ly, fill=False, edgecolor="black", linewidth=1.5))
        colours = {"chair": "tab:blue", "table": "tab:orange", "person": "tab:green"}
        for obj in scene.objects:
            sx, sy, _ = obj.size
            yaw = math.radians(obj.pose.yaw_deg)
            corners = np.array([[-sx / 2, -sy / 2], [sx / 2, -sy / 2], [sx / 2, sy / 2], [-sx / 2, sy / 2]])
            rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
            footprint = corners @ rotation.T + np.array(obj.pose.position[:2])
            low = "low_confidence" in obj.flags
            axes.add_patch(Polygon(footprint, closed=True, fill=False, linewidth=1.2,
                                   edgecolor="red" if low else colours.get(obj.category, "gray")))
            front = np.array(obj.pose.position[:2]) + rotation @ np.array([sx / 2, 0.0])
            axes.plot(*zip(obj.pose.position[:2], front), color="black", linewidth=0.5)
        for patch in scene.patches:
            (cx, cy), (w, d) = patch.centre, patch.size
            axes.add_patch(Rectangle((cx - w / 2, cy - d / 2), w, d, fill=False, linestyle="--",
                                     edgecolor="tab:cyan" if patch.kind == "supply" else "tab:purple", linewidth=1.5))
        for monitor in scene.monitors:
            axes.plot(monitor.position[0], monitor.position[1], marker="x", color="black")
        axes.set_xlim(-0.3, lx + 0.3)
        axes.set_ylim(-0.3, ly + 0.3)
        axes.legend(handles=_legend_handles(scene, colours), loc="upper left", bbox_to_anchor=(1.01, 1.0),
                    fontsize=8, frameon=False)
    axes.set_aspect("equal")
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_title("dense cloud and fitted objects (plan view)")
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)
    return path


def _legend_handles(scene: Scene, colours: dict[str, str]) -> list:
    """One legend entry per kind of thing drawn: each object category present, low confidence, each
    vent kind, the monitors."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Patch(fill=False, edgecolor=colours.get(category, "gray"), label=category)
               for category in sorted({o.category for o in scene.objects})]
    if any("low_confidence" in o.flags for o in scene.objects):
        handles.append(Patch(fill=False, edgecolor="red", label="low confidence"))
    handles += [Patch(fill=False, linestyle="--", edgecolor="tab:cyan" if kind == "supply" else "tab:purple",
                      label=f"{kind} vent") for kind in sorted({p.kind for p in scene.patches})]
    if scene.monitors:
        handles.append(Line2D([], [], marker="x", color="black", linestyle="none", label="monitor"))
    return handles


def frame_jpeg(source: Path, path: Path, width: int = 1024) -> Path:
    """A resized copy of one equirect frame."""
    import cv2

    image = cv2.imread(str(source))
    if image is None:
        raise FileNotFoundError(source)
    scale = width / image.shape[1]
    image = cv2.resize(image, (width, int(round(image.shape[0] * scale))), interpolation=cv2.INTER_AREA)
    cv2.imwrite(str(path), image, [cv2.IMWRITE_JPEG_QUALITY, 85])
    return path
