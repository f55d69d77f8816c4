"""Simulate the paper's critter, learn its senses and actions, and plot what was learned.

    PYTHONPATH=build/python python3 examples/python/learn_and_plot.py [OUT.png]

The figure holds the formation of the sonar ring (Figure 3 of the paper) and the first two
principal motion fields (Figure 6): a rotation and a translation.
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import critter  # noqa: E402


def main(out):
    history = critter.simulate("critter", steps=20000, seed=1)
    model = critter.learn(history)
    sensorium = model.sensoria[0]
    space = sensorium.action_space
    print("groups:", model.groups)
    for p in space.primitives:
        print(f"primitive of PC{p.component + 1}: {p.action.round(2)} (cosine {p.cosine:.3f})")

    x, y = sensorium.positions[:, 0], sensorium.positions[:, 1]
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    axes[0].scatter(x, y)
    for sense, px, py in zip(sensorium.sensors, x, y):
        axes[0].annotate(str(sense), (px, py), textcoords="offset points", xytext=(4, 4))
    axes[0].set_title(f"formation, stress {sensorium.stress:.4f}")
    for k, ax in enumerate(axes[1:]):
        field = space.components[k].field
        ax.quiver(x, y, field[:, 0], field[:, 1], angles="xy")
        ax.scatter(x, y, s=8, color="grey")
        ax.set_title(f"PC{k + 1}: {space.components[k].variance_fraction:.0%} of the variance")
    for ax in axes:
        ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print("wrote", out)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "critter.png")
