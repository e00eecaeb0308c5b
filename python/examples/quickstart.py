"""Quick start: the paper's Fig. 3 (scenario S1) from Python, with matplotlib.

    pip install ./python matplotlib
    python python/examples/quickstart.py [OUT.png]
"""

import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import dtfel

REPO = pathlib.Path(__file__).resolve().parents[2]

# The error model's verdict for the paper's gains (K1 on the oldest sample).
g = dtfel.gains([0.8, 1.0], d="paper")
print(f"Schur {g['schur']}, d = {g['d']}, SPR {g['strictly_positive_real']}")

run = dtfel.simulate(REPO / "scenarios" / "s1.toml")
print(run)
t = run.trace
fig, ax = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
ax[0].plot(t["k"], t["xd"], "k--", lw=1, label="$x_d$")
ax[0].plot(t["k"], t["y"], lw=1, label="$y$")
ax[0].legend(loc="upper right")
ax[1].plot(t["k"], t["e"], lw=1, color="tab:red")
ax[1].set_ylabel("$e$")
ax[2].plot(t["k"], t["theta_hat_1"], lw=1, color="tab:green", label=r"$\hat\theta$")
ax[2].axhline(0.1, color="gray", lw=0.8, ls=":", label=r"$\theta = 0.1$")
ax[2].legend(loc="lower right")
ax[2].set_xlabel("k")
fig.suptitle(f"S1 (Fig. 3): {run.outcome}, RMS error {run.summary['rms_error']:.3g}")
out = sys.argv[1] if len(sys.argv) > 1 else "fig3-python.png"
fig.savefig(out, dpi=120)
print("wrote", out)
