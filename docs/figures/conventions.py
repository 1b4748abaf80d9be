"""Draw docs/figures/conventions.png: the arm and the paper's angle conventions.

Run: .venv/bin/python docs/figures/conventions.py
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Arc

OUT = Path(__file__).with_suffix(".png")


def main() -> None:
    l1, l2, l3, h, d = 0.25, 1.0, 0.8, 1.0, 0.3
    t2, t3 = np.radians(35), np.radians(35)
    phi = t2 + t3
    shoulder = np.array([l1, h])
    elbow = shoulder + l2 * np.array([np.cos(t2), np.sin(t2)])
    down = np.array([np.sin(phi), -np.cos(phi)])
    tool = elbow + l3 * down
    cw = elbow - d * down

    fig, (side, top) = plt.subplots(1, 2, figsize=(11, 5.2), gridspec_kw={"width_ratios": [1.6, 1]})
    ax = side
    ax.plot([0, 0], [0, h], color="0.5", lw=8, solid_capstyle="butt")
    ax.plot([0, l1], [h, h], color="0.5", lw=5)
    ax.plot(*zip(shoulder, elbow), color="tab:blue", lw=5, label="link 2")
    ax.plot(*zip(cw, tool), color="tab:orange", lw=5, label="link 3")
    ax.add_patch(plt.Circle(cw, 0.07, color="0.35", label="counterweight"))
    ax.plot(*tool, "s", color="tab:red", ms=12, label="gripper + payload (tool point)")
    for p in (shoulder, elbow):
        ax.plot(*p, "o", color="k", ms=7)
    ax.plot([shoulder[0], shoulder[0] + 0.5], [h, h], "k:", lw=1)
    ax.add_patch(Arc(shoulder, 0.6, 0.6, theta1=0, theta2=np.degrees(t2), lw=1.5))
    ax.annotate(
        r"$\theta_2$", shoulder + 0.36 * np.array([np.cos(t2 / 2), np.sin(t2 / 2)]), fontsize=14
    )
    ax.plot([elbow[0], elbow[0]], [elbow[1], elbow[1] - 0.55], "k:", lw=1)
    ax.add_patch(Arc(elbow, 0.7, 0.7, theta1=-90, theta2=-90 + np.degrees(phi), lw=1.5))
    ax.annotate(r"$\phi=\theta_2+\theta_3$", elbow + np.array([0.05, -0.5]), fontsize=13)
    # theta3 = 0 puts link 3 at right angles to link 2 (straight down when theta2 = 0).
    perp = np.degrees(t2) - 90
    ref = elbow + 0.5 * np.array([np.cos(np.radians(perp)), np.sin(np.radians(perp))])
    ax.plot(*zip(elbow, ref), ":", color="tab:green", lw=1.2)
    ax.add_patch(
        Arc(elbow, 0.45, 0.45, theta1=perp, theta2=perp + np.degrees(t3), lw=1.5, color="tab:green")
    )
    ax.annotate(
        r"$\theta_3$",
        elbow
        + 0.3
        * np.array(
            [
                np.cos(np.radians(perp + np.degrees(t3) / 2)),
                np.sin(np.radians(perp + np.degrees(t3) / 2)),
            ]
        )
        + np.array([0.03, 0.0]),
        fontsize=14,
        color="tab:green",
    )
    ax.annotate(r"$l_1$", (l1 / 2 - 0.03, h + 0.05), fontsize=13)
    ax.annotate(r"$l_2$", (shoulder + elbow) / 2 + np.array([-0.1, 0.08]), fontsize=13)
    ax.annotate(r"$l_3$ (tool)", (elbow + tool) / 2 + np.array([0.08, 0.0]), fontsize=13)
    ax.annotate("d", (elbow + cw) / 2 + np.array([-0.1, 0.02]), fontsize=12)
    ax.annotate("waist axis", (0.03, 0.15), fontsize=10, rotation=90)
    ax.set_title("side view, in the waist's vertical plane (r, z)")
    ax.set_xlabel("r: radial, Drake link-1 x [m]")
    ax.set_ylabel("z: up [m]")
    ax.set_aspect("equal")
    ax.set_xlim(-0.2, 2.0)
    ax.set_ylim(-0.05, 1.9)
    ax.legend(loc="lower right", fontsize=9)
    ax.grid(alpha=0.3)

    ax = top
    t1 = np.radians(30)
    r = l1 + l2 * np.cos(t2) + l3 * np.sin(phi)
    ax.plot([0, r * np.cos(t1)], [0, r * np.sin(t1)], color="tab:blue", lw=4)
    ax.plot([0, 1.2], [0, 0], "k:", lw=1)
    ax.plot(0, 0, "o", color="0.5", ms=14)
    ax.add_patch(Arc((0, 0), 0.8, 0.8, theta1=0, theta2=30, lw=1.5))
    ax.annotate(r"$\theta_1$", (0.45, 0.1), fontsize=14)
    ax.annotate("world x", (1.0, -0.1), fontsize=10)
    ax.set_title("top view: theta1 about the vertical axis")
    ax.set_xlabel("world x [m]")
    ax.set_ylabel("world y [m]")
    ax.set_aspect("equal")
    ax.set_xlim(-0.3, 1.8)
    ax.set_ylim(-0.4, 1.2)
    ax.grid(alpha=0.3)
    fig.suptitle(
        "armopt conventions (Hou, DeSilva and Wright 1980, Figure 4): phi = 0 hangs link 3 straight down"
    )
    fig.tight_layout()
    fig.savefig(OUT, dpi=110)


if __name__ == "__main__":
    main()
