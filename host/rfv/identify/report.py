"""What `rfv identify` writes: identified.toml (a parameter set every --params option loads),
coefficients.toml (docs/identify.md), report.md (parameters with standard errors, what is not
identifiable and why, correlation matrix, sensitivity, RMS before/after, coefficient bounds) and
per segment a PNG of measured vs simulated (start and identified parameters) with residuals."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rfv.identify import coefficients as coef
from rfv.identify.fit import IC_NAMES, FitResult, simulate_segment
from rfv.identify.segments import INS_SIGNALS, SIGNALS, UNITS, Segment
from rfv.model.params import KEYS, Params

PRIOR_REL = 1.0  # prior range of a not-identifiable parameter: start * (1 -/+ PRIOR_REL), clipped at 0
PLOT_SIGNALS = (("alpha", r"$\alpha$ [rad]"), ("alpha_dot", r"$\dot\alpha = \omega_x$ [rad/s]"),
                ("sigma_dot", r"$\dot\sigma$ [rad/s]"), ("theta1", r"$\theta_1$ [rad]"))


def rms_table(segments: list[Segment], r: FitResult) -> dict:
    """signal -> (RMS before, RMS after) over all segments: before = start parameters with the
    initial conditions read from the data (as rfv validate) and no INS delay; after = identified
    parameters with the fitted initial conditions and INS delay. Sigma and the wheel angles are
    compared after removing their mean offset in both cases (their zero is arbitrary)."""
    acc = {s: [0.0, 0.0, 0] for s in SIGNALS}
    for seg, ic in zip(segments, r.ic):
        before = simulate_segment(seg, r.start, None, 0.0)
        after = simulate_segment(seg, r.params, ic, r.ins_delay)
        for s in SIGNALS:
            m = seg.fresh if s in INS_SIGNALS else np.ones(len(seg.k), bool)
            for j, pred in ((0, before), (1, after)):
                e = pred[s][m] - seg.meas[s][m]
                if s in ("sigma", "theta1", "theta2"):
                    e = e - e.mean()
                acc[s][j] += float(e @ e)
            acc[s][2] += int(m.sum())
    return {s: (math.sqrt(a / n), math.sqrt(b / n)) for s, (a, b, n) in acc.items()}


def prior_ranges(r: FitResult) -> dict:
    out = {}
    for k in r.not_identifiable:
        v = getattr(r.start, k)
        out[k] = (max(0.0, v * (1 - PRIOR_REL)) if v >= 0 else v * (1 + PRIOR_REL), v * (1 + PRIOR_REL) if v >= 0
                  else min(0.0, v * (1 - PRIOR_REL)))
    return out


def bounds(r: FitResult, coverage_sigma: float):
    return coef.coefficient_bounds(r.params, r.fitted + r.not_identifiable, _cov_with_dropped(r),
                                   r.not_identifiable, prior_ranges(r), coverage_sigma)


def _cov_with_dropped(r: FitResult) -> np.ndarray:
    n = len(r.fitted) + len(r.not_identifiable)
    cov = np.zeros((n, n))
    cov[:len(r.fitted), :len(r.fitted)] = r.cov
    return cov


def format_params(r: FitResult, sources: list[str]) -> str:
    lines = ["# Parameter set identified by rfv identify from " + ", ".join(Path(s).name for s in sources) + ".",
             "# Loadable by every --params option (rfv.model.params.load_params). SI units.",
             "# Fitted values carry their standard error; the others are the start set's."]
    for k in KEYS:
        v = getattr(r.params, k)
        if k in r.stderr:
            note = f"fitted, standard error {r.stderr[k]:.3g} ({100 * r.stderr[k] / abs(v):.2g} %)" if v else \
                f"fitted, standard error {r.stderr[k]:.3g}"
        elif k in r.not_identifiable:
            note = ("NOT identifiable from these captures: value pulled to the start "
                    f"{getattr(r.start, k):.6g} by a prior (data and prior give {r.estimates[k]:.4g} +/- "
                    f"{r.estimate_se[k]:.2g})")
        else:
            note = "fixed (start value)"
        lines += [f"# {k}: {note}", f"{k} = {v!r}"]
    return "\n".join(lines) + "\n"


def format_estimates(r: FitResult) -> str:
    """estimates.toml: every parameter asked for with its estimate, standard error and whether it
    is identifiable; the correlation matrix of the identifiable ones; the INS latency."""
    t = lambda v: "nan" if not math.isfinite(v) else repr(float(v))  # noqa: E731
    lines = ["# Estimates of rfv identify (SI units). identifiable = false: the data do not determine the",
             "# parameter (value and stderr are then those of the fit with a prior at the start value).",
             f"fitted = [{', '.join(repr(k) for k in r.fitted)}]".replace("'", '"'),
             f"not_identifiable = [{', '.join(repr(k) for k in r.not_identifiable)}]".replace("'", '"'),
             f"ins_delay_s = {t(r.ins_delay)}", f"ins_delay_stderr_s = {t(r.ins_delay_se)}",
             f"condition_number = {t(r.condition)}",
             "correlation = [" + ", ".join("[" + ", ".join(t(v) for v in row) + "]" for row in r.corr) + "]", ""]
    for k in r.fitted + r.not_identifiable:
        lines += [f"[parameters.{k}]", f"start = {t(getattr(r.start, k))}", f"value = {t(r.estimates[k])}",
                  f"stderr = {t(r.estimate_se[k])}",
                  f"identifiable = {'false' if k in r.not_identifiable else 'true'}"]
        if k in r.reasons:
            lines.append("reason = " + '"' + r.reasons[k].replace('"', "'") + '"')
        lines.append("")
    return "\n".join(lines)


def write_report(out: Path, segments: list[Segment], r: FitResult, sources: list[str], coverage_sigma: float,
                 elapsed_s: float, jobs: int) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    written = []
    p_path = out / "identified.toml"
    p_path.write_text(format_params(r, sources), encoding="utf-8")
    written.append(p_path)
    e_path = out / "estimates.toml"
    e_path.write_text(format_estimates(r), encoding="utf-8")
    written.append(e_path)
    b = bounds(r, coverage_sigma)
    c_path = out / "coefficients.toml"
    coef.write_coefficients(c_path, b, coverage_sigma, "rfv identify " + " ".join(sources))
    written.append(c_path)
    rms = rms_table(segments, r)
    written += _plots(out, segments, r)
    md = _markdown(segments, r, sources, rms, b, coverage_sigma, elapsed_s, jobs, [w.name for w in written])
    m_path = out / "report.md"
    m_path.write_text(md, encoding="utf-8")
    written.append(m_path)
    return written


def _markdown(segments, r: FitResult, sources, rms, b, coverage_sigma, elapsed_s, jobs, files) -> str:
    L = [f"# System identification: {', '.join(Path(s).name for s in sources)}", ""]
    total = sum(s.duration for s in segments)
    L += [f"{len(segments)} segment(s), {total:.1f} s with the wheels on the ground and a fresh INS; "
          f"{r.n} residuals; {r.iterations} Levenberg-Marquardt iterations in {elapsed_s:.1f} s ({jobs} job(s)).", "",
          "| segment | start [s board time] | duration [s] | samples |", "|---|---|---|---|"]
    for s in segments:
        L.append(f"| {s.label} | {s.t0:.3f} | {s.duration:.2f} | {len(s.k)} |")
    L += ["", "## Parameters", "", "| parameter | start | identified | standard error | relative | status |",
          "|---|---|---|---|---|---|"]
    for k in KEYS:
        v0, v = getattr(r.start, k), getattr(r.params, k)
        if k in r.stderr:
            se = r.stderr[k]
            L.append(f"| {k} | {v0:.6g} | {v:.6g} | {se:.3g} | {100 * se / abs(v):.3g} % | fitted |")
        elif k in r.not_identifiable:
            L.append(f"| {k} | {v0:.6g} | **not identifiable** | - | - | prior at start: {v:.4g} |")
        else:
            L.append(f"| {k} | {v0:.6g} | {v:.6g} | - | - | fixed |")
    L += ["", f"INS latency (estimated with the parameters, a nuisance unknown): {1e3 * r.ins_delay:.3f} ms "
              f"+/- {1e3 * r.ins_delay_se:.3f} ms.", ""]
    if r.not_identifiable:
        L += ["## Not identifiable from these captures", ""]
        for k in r.not_identifiable:
            L.append(f"- **{k}** cannot be determined from this data: {r.reasons[k]}.")
        L.append("")
    else:
        L += ["Every fitted parameter is determined by the data (relative standard error within the limit).", ""]
    L += ["## Correlation of the estimates", "", "| | " + " | ".join(r.fitted) + " |",
          "|---|" + "---|" * len(r.fitted)]
    for i, k in enumerate(r.fitted):
        L.append(f"| {k} | " + " | ".join(f"{r.corr[i, j]:+.3f}" for j in range(len(r.fitted))) + " |")
    L += ["", "Singular values of the sensitivity matrix (residuals per relative change of each fitted "
              "parameter, initial conditions eliminated): " + ", ".join(f"{v:.3g}" for v in r.singular_values)
          + f"; condition number {r.condition:.3g}.", "",
          f"Standard errors: s^2 tau (J^T J)^-1 with the weighted residual variance s^2 = {r.rss / max(r.n, 1):.3g} "
          f"and the residuals' autocorrelation time tau = {r.tau:.2f} samples.", "",
          "## RMS error before / after", "",
          "Before: start parameters, initial conditions read from the data. After: identified parameters, "
          "fitted initial conditions and INS latency. sigma and the wheel angles without their mean offset.", "",
          "| signal | unit | before | after | noise level used |", "|---|---|---|---|---|"]
    for s in SIGNALS:
        L.append(f"| {s} | {UNITS[s]} | {rms[s][0]:.4g} | {rms[s][1]:.4g} | {r.noise[s]:.3g} |")
    L += ["", f"## Coefficient bounds for control (`coefficients.toml`, value -/+ {coverage_sigma:g} sigma)", "",
          "| coefficient | expr | value | lower | upper | unit | identifiable |", "|---|---|---|---|---|---|---|"]
    for x in b:
        L.append(f"| {x.name} | `{x.expr}` | {x.value:.6g} | {x.lower:.6g} | {x.upper:.6g} | {x.unit} | "
                 f"{'yes' if x.identifiable else '**no** (prior range)'} |")
    L += ["", "## Initial conditions fitted per segment", "", "| segment | " + " | ".join(IC_NAMES) + " |",
          "|---|" + "---|" * len(IC_NAMES)]
    for s, ic in zip(segments, r.ic):
        L.append(f"| {s.label} | " + " | ".join(f"{v:.5g}" for v in ic) + " |")
    L += ["", "Files: " + ", ".join(f"`{f}`" for f in files), ""]
    return "\n".join(L)


def _plots(out: Path, segments: list[Segment], r: FitResult) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for seg, ic in zip(segments, r.ic):
        before = simulate_segment(seg, r.start, None, 0.0)
        after = simulate_segment(seg, r.params, ic, r.ins_delay)
        t = seg.k * seg.dt
        fig, axes = plt.subplots(len(PLOT_SIGNALS), 2, figsize=(13, 9), sharex=True, constrained_layout=True,
                                 gridspec_kw={"width_ratios": [3, 2]})
        for row, (s, label) in enumerate(PLOT_SIGNALS):
            m = seg.fresh if s in INS_SIGNALS else np.ones(len(t), bool)
            ax, axr = axes[row]
            ax.plot(t[m], seg.meas[s][m], ".", ms=1.2, color="0.35", label="measured")
            ax.plot(t, before[s], "-", lw=0.9, color="C1", label="start parameters")
            ax.plot(t, after[s], "-", lw=1.1, color="C0", label="identified")
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
            axr.plot(t[m], after[s][m] - seg.meas[s][m], ".", ms=1.0, color="C0")
            axr.set_ylabel(f"residual [{UNITS[s]}]")
            axr.grid(True, alpha=0.3)
            if row == 0:
                ax.legend(loc="upper right", fontsize=8, markerscale=6)
                axr.set_title("identified - measured", fontsize=9)
        axes[-1, 0].set_xlabel("t [s] from the segment start")
        axes[-1, 1].set_xlabel("t [s] from the segment start")
        fig.suptitle(f"rfv identify: {seg.label} ({seg.duration:.1f} s)", fontsize=10)
        path = out / f"segment_{Path(seg.source).stem}_{seg.number}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        written.append(path)
    return written
