"""Draws the FMU's icon, modelDescription/model.png (200 x 200 px): an airship towing a
tether that sags to an end body. Run it when the picture should change; build/package zips
the checked-in PNG. No text (no fonts), no metadata with a date or version: the same
matplotlib draws the same bytes.

    .venv/bin/python build/icon.py
"""

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Ellipse, Polygon, Rectangle  # noqa: E402

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "modelDescription",
                   "model.png")


def main():
    fig = plt.figure(figsize=(2, 2), dpi=100)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set_xlim(0, 100)
    ax.set_ylim(0, 100)
    ax.axis("off")
    ax.add_patch(Rectangle((0, 0), 100, 100, color="#e8f1fa"))
    # The airship: hull, fins, gondola.
    ax.add_patch(Polygon([(18, 84), (10, 92), (16, 84), (10, 76)], color="#4a6b8a"))
    ax.add_patch(Ellipse((42, 84), 56, 20, color="#7f9fbf"))
    ax.add_patch(Rectangle((38, 72), 10, 4, color="#4a6b8a"))
    # The tether: a catenary from the gondola down to the body, with its lumped masses.
    s = np.linspace(0, 1, 60)
    x = 43 + 32 * s
    y = 72 - 56 * s + 14 * np.sin(np.pi * s) * (1 - s)
    ax.plot(x, y, color="#2b2b2b", linewidth=2.2, solid_capstyle="round")
    k = np.linspace(0, 59, 9).astype(int)[1:-1]
    ax.plot(x[k], y[k], "o", color="#2b2b2b", markersize=3.5)
    # The end body.
    ax.add_patch(Rectangle((69, 8), 12, 10, color="#d9822b"))
    fig.savefig(OUT, dpi=100, metadata={"Software": None})
    plt.close(fig)


if __name__ == "__main__":
    main()
