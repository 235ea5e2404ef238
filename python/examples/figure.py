"""Model D's chord angle θ(t) with the switch angles ±Ψ, from jetflex's arrays (docs/src/python.md).

    python python/examples/figure.py [OUT.png]

Runs scenes/model_d.toml (Table II, Model D at 60 L/min) and saves the figure (default
model_d_theta.png).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import jetflex  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def main(out: str = "model_d_theta.png") -> None:
    scene = jetflex.Scene.load(ROOT / "scenes" / "model_d.toml")
    result = jetflex.run(scene)
    # The first 4 s: the start from the paper's 1 rad bend, then the steady oscillation.
    keep = result.trace["t_s"] <= 4.0
    t = result.trace["t_s"][keep]
    theta = result.trace["model_d_theta_deg"][keep]
    a = result.summary["actuators"][0]
    psi = a["psi_deg"]

    fig, ax = plt.subplots(figsize=(7.0, 3.0), dpi=150)
    ax.plot(t, theta, lw=0.8, color="#1f5fa8", label="θ (chord angle)")
    for y in (psi, -psi):
        ax.axhline(y, color="#c0392b", lw=0.8, ls="--")
    ax.text(t[-1], psi, " +Ψ", va="bottom", color="#c0392b")
    ax.text(t[-1], -psi, " −Ψ", va="top", color="#c0392b")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("θ (°)")
    ax.set_title(
        f"Model D at {a['flow_lpm']:.0f} L/min: {a['frequency_hz']:.2f} Hz, "
        f"amplitude {a['amplitude_deg']:.1f}°, Ψ = {psi:.1f}°"
    )
    ax.set_xlim(0.0, float(t[-1]) * 1.06)
    fig.tight_layout()
    fig.savefig(out)
    print(f"{out}: {len(t)} samples plotted, f = {a['frequency_hz']:.3f} Hz")


if __name__ == "__main__":
    main(*sys.argv[1:2])
