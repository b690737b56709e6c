"""Validation report: overlays like the paper's Figs. 4-7 (solid simulated, dashed measured) as
PNG files and the RMS error per signal as CSV and markdown."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from rfv.validate.compare import SIGNALS, Comparison

FIGURES = (
    ("fig4_alpha.png", "Fig. 4: pitch", [("alpha", r"$\alpha$ [rad]"), ("alpha_dot", r"$\dot\alpha$ [rad/s]")]),
    ("fig5_sigma.png", "Fig. 5: yaw", [("sigma", r"$\sigma$ [rad]"), ("sigma_dot", r"$\dot\sigma$ [rad/s]")]),
    ("fig6_wheels.png", "Fig. 6: wheels", [(("theta1", "theta2"), r"$\theta_1, \theta_2$ [rad]"),
                                          ("yF_dot", r"$\dot y_F$ [m/s]")]),
)
FIG7 = ("fig7_upside_down.png", "Fig. 7: upside down (gyroscopic)",
        [("alpha", r"$\alpha$ [rad]"), ("alpha_dot", r"$\dot\alpha$ [rad/s]")])
#: Every file write_report may write into its directory.
REPORT_FILES = tuple(f[0] for f in FIGURES) + (FIG7[0], "rms_errors.csv", "rms_errors.md")


def display_name(name: str) -> str:
    """A file name as text for titles and markdown: bytes that are not UTF-8 (a Linux file
    name may hold any byte; Python keeps them as surrogate escapes) are shown as U+FFFD."""
    return str(name).encode("utf-8", "surrogateescape").decode("utf-8", "replace")


def write_report(c: Comparison, out_dir: str | Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    figs = list(FIGURES) + ([FIG7] if abs(math.cos(c.s0[3])) < 0.5 or math.cos(c.s0[3]) < 0 else [])
    for fname, title, panels in figs:
        fig, axes = plt.subplots(len(panels), 1, figsize=(9, 6.5), sharex=True, constrained_layout=True)
        for ax, (names, ylabel) in zip(axes, panels):
            names = names if isinstance(names, tuple) else (names,)
            for k, name in enumerate(names):
                color = f"C{k}"
                ax.plot(c.t, c.simulated[name], "-", color=color, lw=1.4, label=f"{name} simulated")
                ax.plot(c.t, c.measured[name], "--", color=color, lw=1.1, label=f"{name} measured")
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=8)
            rms = ", ".join(f"{n} {c.rms[n]:.3g}" for n in names)
            ax.set_title(f"RMS error: {rms}", loc="right", fontsize=9)
        axes[-1].set_xlabel("t [s] from the initial condition")
        fig.suptitle(f"{title} -- solid simulated ({display_name(c.params_name)}), dashed measured "
                     f"({display_name(Path(c.source).name)})",
                     fontsize=10)
        path = out / fname
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    units = dict(SIGNALS)
    with open(out / "rms_errors.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["signal", "unit", "rms_error", "measured_rms"])
        for name, unit in SIGNALS:
            w.writerow([name, unit, f"{c.rms[name]:.6g}", f"{_rms(c.measured[name]):.6g}"])
    written.append(out / "rms_errors.csv")
    lines = [f"# Validation of `{display_name(c.params_name)}` against `{display_name(c.source)}`", "",
             f"{c.samples} samples ({c.t[-1]:.2f} s) from the first fresh INS sample; {c.seq_gaps} frames lost "
             f"in the capture; rates low-pass filtered with filtfilt (4th-order Butterworth, {c.cutoff_hz:g} Hz).",
             "", "Initial conditions (from the capture): " + ", ".join(
                 f"{n} = {v:.4g}" for n, v in zip(("x", "y", "sigma", "alpha", "theta1", "theta2", "yF_dot",
                                                    "sigma_dot", "alpha_dot"), c.s0)), "",
             "| signal | unit | RMS error | RMS of the measured signal |", "|---|---|---|---|"]
    for name, unit in SIGNALS:
        lines.append(f"| {name} | {unit} | {c.rms[name]:.4g} | {_rms(c.measured[name]):.4g} |")
    lines += ["", "Figures: " + ", ".join(f"`{p.name}`" for p in written if p.suffix == ".png"), ""]
    (out / "rms_errors.md").write_text("\n".join(lines))
    written.append(out / "rms_errors.md")
    return written


def _rms(x) -> float:
    import numpy as np

    return float(np.sqrt(np.mean(np.asarray(x) ** 2)))
