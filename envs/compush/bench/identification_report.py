"""The identification's report: identify.json (every run), identify.md (the tables) and its figures, from the document.

The document is what ``baselines/identify.py`` builds: the command, the arguments, the study's
targets, the simulation's fits per friction tier and the experiment's, and every run (the fits
are :mod:`compush.bench.identification`'s).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any


def write_report(doc: dict[str, Any], out: Path) -> list[str]:
    """Writes identify.json, the figures and identify.md into ``out``; returns the summary lines."""
    (out / "identify.json").write_text(json.dumps(json_safe(doc), indent=1) + "\n", encoding="utf-8")
    figures = write_figures(doc, out)
    summary = summary_lines(doc)
    (out / "identify.md").write_text(markdown(doc, figures, summary), encoding="utf-8")
    return summary


def json_safe(v: Any) -> Any:
    """``v`` with every NaN as None (JSON has no NaN), through dicts, lists and tuples."""
    if isinstance(v, float):
        return None if math.isnan(v) else v
    if isinstance(v, dict):
        return {k: json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_safe(x) for x in v]
    return v


def _f(v: Any, digits: int = 2) -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def fit_caveats(fit: dict[str, Any], aggregate: dict[str, Any]) -> list[str]:
    """The indented lines that qualify a fit: not within tolerance, other crossings, trials that
    ended at the centroid."""
    lines = []
    if not fit["within_tol"]:
        lines.append("    " + jump_text(fit))
    if crossings_text(fit):
        lines.append("    " + crossings_text(fit))
    if aggregate["at_centroid"]:
        lines.append(f"    {aggregate['at_centroid']} off-centre trial(s) at the centroid (first heading accepted)")
    return lines


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """The summary printed at the end and shown at the top of identify.md: each fit and what it predicts."""
    t = doc["targets"]
    lines = ["summary (fitted = matched to the study's number; predicted = what the fit gives):"]
    for tier, entry in doc["sim"]["tiers"].items():
        fit = entry["fit"]
        if not fit["fitted"]:
            lines.append(f"  sim {tier}: error never crosses {t['sim']['error_mm']} mm on the sweep; no fit")
            continue
        a = fit["run"]["aggregate"]
        lines.append(
            f"  sim {tier}: v = {fit['speed_mm_s']:.2f} mm/s fitted (error {a['error_mm']:.2f} mm = "
            f"{a['error_pct']:.2f} %D, target {t['sim']['error_mm']}); predicted line {a['line_s']:.1f} s "
            f"(study {t['sim']['line_s']}, x{a['line_s'] / t['sim']['line_s']:.2f}), total {a['total_s']:.1f} s "
            f"(study {t['sim']['total_s']}, x{a['total_s'] / t['sim']['total_s']:.2f}), LoAs "
            f"{a['phases_converged']}/{a['phases']}"
        )
        lines += fit_caveats(fit, a)
    lab = doc["lab"]
    if lab:
        fit = lab["fit"]
        if not fit["fitted"]:
            lines.append(f"  lab: time per line never crosses {t['lab']['line_s']} s on the sweep; no fit")
        else:
            a = fit["run"]["aggregate"]
            lines.append(
                f"  lab: v_lab = {fit['speed_mm_s']:.2f} mm/s fitted (line {a['line_s']:.2f} s, target "
                f"{t['lab']['line_s']}); predicted error {a['error_mm']:.2f} mm = {a['error_pct']:.2f} %D "
                f"(study {t['lab']['error_mm']}, x{a['error_mm'] / t['lab']['error_mm']:.2f}), total "
                f"{a['total_s']:.1f} s (study {t['lab']['total_s']}), LoAs {a['phases_converged']}/{a['phases']}"
            )
            lines += fit_caveats(fit, a)
            best: dict[str, dict[str, Any]] = {}
            for s in lab["sensitivity"]:
                if s["field"] not in best or s["toward_target_mm"] > best[s["field"]]["toward_target_mm"]:
                    best[s["field"]] = s
            efit = lab.get("error_fit")
            if efit and efit.get("fitted"):
                e = efit["run"]["aggregate"]
                lines.append(
                    f"  lab: {efit['field']} = {efit['value']:g} fitted at v_lab (error {e['error_mm']:.2f} mm, target "
                    f"{t['lab']['error_mm']}); predicted line {e['line_s']:.1f} s (study {t['lab']['line_s']}, "
                    f"x{e['line_s'] / t['lab']['line_s']:.2f}), total {e['total_s']:.1f} s "
                    f"(study {t['lab']['total_s']}), "
                    f"LoAs {e['phases_converged']}/{e['phases']}"
                )
            elif efit:
                lines.append(
                    f"  lab: {efit['field']} not fitted ({efit.get('reason', 'the error never crosses the target')})"
                )
            lines.append("  lab sensitivity, each field's value that moves the error most toward the study's:")
            for s in sorted(best.values(), key=lambda s: -s["toward_target_mm"]):
                lines.append(
                    f"    {s['field']} = {s['value']:g}: error {s['run']['aggregate']['error_mm']:.2f} mm "
                    f"({s['delta_error_mm']:+.2f} mm; {s['toward_target_mm']:+.2f} mm toward the target)"
                )
    lines += [f"  note: {n}" for n in doc["notes"]]
    return lines


def jump_text(fit: dict[str, Any]) -> str:
    """Why the fit is not within tolerance (a jump across the target, or too few runs)."""
    b = fit["bracket"]
    lo, hi = b["speed_mm_s"]
    vlo, vhi = b[fit["metric"]]
    if fit.get("closest_only"):
        return (
            f"the target is not reached on the working branch ({lo:.2f}-{hi:.2f} mm/s): the closest "
            f"{fit['metric']} there, residual {fit['residual'] * 100:+.1f} %"
        )
    if not fit["jump"]:
        return (
            f"not met to tolerance after {fit['refine_runs']} runs (bracket {lo:.3f}-{hi:.3f} mm/s, "
            f"{fit['metric']} {vlo:.2f}-{vhi:.2f}; residual {fit['residual'] * 100:+.1f} %)"
        )
    return (
        f"not met to tolerance: {fit['metric']} jumps from {vlo:.2f} to {vhi:.2f} between {lo:.3f} and "
        f"{hi:.3f} mm/s, across the target {fit['target']} (residual at the fit {fit['residual'] * 100:+.1f} %)"
    )


def crossings_text(fit: dict[str, Any]) -> str:
    """Names the other crossings of the sweep curve (the fit is then not unique)."""
    others = fit["crossings_mm_s"][1:]
    if not others:
        return ""
    return (
        f"the sweep also crosses the target near {', '.join(f'{v:.2f}' for v in others)} mm/s: "
        "the fit is not unique (the fastest crossing is the one refined)"
    )


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return [
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *("| " + " | ".join(r) + " |" for r in rows),
        "",
    ]


def _run_row(run: dict[str, Any], first: str) -> list[str]:
    a = run["aggregate"]
    return [
        first,
        _f(a["error_mm"]),
        _f(a["error_pct"]),
        _f(a["line_s"], 1),
        _f(a["total_s"], 1),
        f"{a['phases_converged']}/{a['phases']}",
        " ".join(_f(p["error_mm"], 1) for p in run["positions"]),
    ]


RUN_HEADER = ["", "error (mm)", "error (%D)", "line (s)", "total (s)", "LoAs", "error per position 0-4 (mm)"]


def markdown(doc: dict[str, Any], figures: list[str], summary: list[str]) -> str:
    """identify.md: the command, the summary, the fits, every sweep's table, the figures, what was skipped."""
    t = doc["targets"]
    md = [
        "# Identifying the parameters the study did not give",
        "",
        "```sh",
        doc["command"],
        "```",
        "",
        f"compush {doc['compush_version']}; every number below is from this command (identify.json has every run).",
        "Error: mean over the four off-centre positions (1-4); times: mean over all five (0-4). A line's time "
        "is its phase's duration; the total is the episode's elapsed time (phases, settling and moves).",
        "",
        "```text",
        *summary,
        "```",
        "",
        "## Fits: what was fitted, what is predicted",
        "",
    ]
    rows = []
    for tier, entry in doc["sim"]["tiers"].items():
        fit = entry["fit"]
        if fit["fitted"]:
            a = fit["run"]["aggregate"]
            rows.append(
                [
                    f"sim, {tier}",
                    f"pusher.speed = {fit['speed_mm_s']:.2f} mm/s",
                    f"error {a['error_mm']:.2f} mm vs {t['sim']['error_mm']} ({fit['residual'] * 100:+.1f} %)"
                    + ("" if fit["within_tol"] else "; " + jump_text(fit))
                    + ("; " + crossings_text(fit) if crossings_text(fit) else ""),
                    f"line {a['line_s']:.1f} s vs {t['sim']['line_s']} (x{a['line_s'] / t['sim']['line_s']:.2f}); "
                    f"total {a['total_s']:.1f} s vs {t['sim']['total_s']} (x{a['total_s'] / t['sim']['total_s']:.2f})",
                ]
            )
    lab = doc["lab"]
    if lab and lab["fit"]["fitted"]:
        fit = lab["fit"]
        a = fit["run"]["aggregate"]
        rows.append(
            [
                "lab",
                f"pusher.speed = {fit['speed_mm_s']:.2f} mm/s",
                f"line {a['line_s']:.2f} s vs {t['lab']['line_s']} ({fit['residual'] * 100:+.1f} %)"
                + ("" if fit["within_tol"] else "; " + jump_text(fit))
                + ("; " + crossings_text(fit) if crossings_text(fit) else ""),
                f"error {a['error_mm']:.2f} mm ({a['error_pct']:.2f} %D) vs {t['lab']['error_mm']} "
                f"(x{a['error_mm'] / t['lab']['error_mm']:.2f}); total {a['total_s']:.1f} s vs {t['lab']['total_s']}",
            ]
        )
    md += _table(["scenario", "free parameter (fitted)", "fitted to", "predictions"], rows)
    for tier, entry in doc["sim"]["tiers"].items():
        md += [f"## Simulation, tier `{tier}`: push-speed sweep", ""]
        md += _table(["speed (mm/s)", *RUN_HEADER[1:]], [_run_row(r, _f(r["speed_mm_s"])) for r in entry["sweep"]])
        if entry["lag"]:
            md += [f"Response lag at the fitted speed ({entry['fit']['speed_mm_s']:.2f} mm/s):", ""]
            md += _table(
                ["lag (s)", *RUN_HEADER[1:]],
                [_run_row(r, f"{lag:g}") for lag, r in zip(doc["args"]["lags_s"], entry["lag"], strict=True)],
            )
        if entry["modes"]:
            md += ["Pusher modes at the fitted speed:", ""]
            md += _table(["mode", *RUN_HEADER[1:]], [_run_row(r, r["mode"]) for r in entry["modes"]])
    if lab:
        md += [f"## Experiment: push-speed sweep ({doc['args']['seeds']} trials per position)", ""]
        md += _table(["speed (mm/s)", *RUN_HEADER[1:]], [_run_row(r, _f(r["speed_mm_s"])) for r in lab["sweep"]])
        if lab["sensitivity"]:
            base = lab["fit"]["run"]["aggregate"]
            md += [
                f"## Experiment: one-at-a-time sensitivity at v_lab = {lab['fit']['speed_mm_s']:.2f} mm/s",
                "",
                f"Baseline (the lab preset at v_lab): error {base['error_mm']:.2f} mm, line {base['line_s']:.1f} s; "
                f"the study: {t['lab']['error_mm']} mm, {t['lab']['line_s']} s. 'Toward target' is how much closer "
                "(+) or farther (-) the error is from the study's.",
                "",
            ]
            md += _table(
                ["field = value", *RUN_HEADER[1:3], "Δ error (mm)", "toward target (mm)", *RUN_HEADER[3:]],
                [
                    [
                        *_run_row(s["run"], f"{s['field']} = {s['value']:g}")[:3],
                        f"{s['delta_error_mm']:+.2f}",
                        f"{s['toward_target_mm']:+.2f}",
                        *_run_row(s["run"], "")[3:],
                    ]
                    for s in lab["sensitivity"]
                ],
            )
        if lab["modes"]:
            md += ["Pusher modes at v_lab:", ""]
            md += _table(["mode", *RUN_HEADER[1:]], [_run_row(r, r["mode"]) for r in lab["modes"]])
        efit = lab.get("error_fit")
        if efit and efit.get("sweep"):
            md += [f"## Experiment: `{efit['field']}` fitted to the error at v_lab", ""]
            rows = [_run_row(e["run"], f"{e['value']:g}") for e in efit["sweep"]]
            if efit.get("fitted"):
                rows.append(_run_row(efit["run"], f"**{efit['value']:g}** (fit)"))
            md += _table([efit["field"], *RUN_HEADER[1:]], rows)
    if figures:
        md += ["## Figures", "", *(f"![{name}]({name})" for name in figures), ""]
    if doc["notes"]:
        md += ["## Skipped", "", *(f"- {n}" for n in doc["notes"]), ""]
    return "\n".join(md)


def write_figures(doc: dict[str, Any], out: Path) -> list[str]:
    """speed.png, lag.png (where the lag was swept) and lab-sensitivity.png; [] without matplotlib."""
    try:
        import matplotlib
        import matplotlib.ticker

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("note: matplotlib is absent; no figures", flush=True)
        return []
    t = doc["targets"]
    names = []
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    curves: list[tuple[str, list[dict[str, Any]], dict[str, Any], str]] = [
        (f"sim {tier}", e["sweep"], e["fit"], "-") for tier, e in doc["sim"]["tiers"].items()
    ]
    if doc["lab"]:
        curves.append(("lab", doc["lab"]["sweep"], doc["lab"]["fit"], "--"))
    all_speeds = [r["speed_mm_s"] for _, sweep, _, _ in curves for r in sweep]
    x_lo, x_hi = min(all_speeds, default=1.0), max(all_speeds, default=100.0)
    for ax, metric, ylabel in (
        (axes[0], "error_mm", "mean error, positions 1-4 (mm)"),
        (axes[1], "line_s", "mean time per line (s)"),
    ):
        for name, sweep, fit, style in curves:
            x = [r["speed_mm_s"] for r in sweep]
            y = [r["aggregate"][metric] for r in sweep]
            (line,) = ax.plot(x, y, style, marker="o", ms=3, label=name)
            if fit["fitted"]:
                ax.plot([fit["speed_mm_s"]], [fit["run"]["aggregate"][metric]], "*", ms=12, color=line.get_color())
        ax.axhline(t["sim"][metric], color="k", lw=0.8, label="study, simulation")
        if doc["lab"]:
            ax.axhline(t["lab"][metric], color="k", lw=0.8, ls=":", label="study, experiment")
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xticks([t for t in (1, 2, 5, 10, 20, 50, 100) if x_lo <= t <= x_hi])
        ax.set_xlabel("push speed (mm/s)")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("binary search against push speed (stars: fitted points)")
    fig.tight_layout()
    fig.savefig(out / "speed.png", dpi=110)
    plt.close(fig)
    names.append("speed.png")

    lagged = {tier: e for tier, e in doc["sim"]["tiers"].items() if e["lag"]}
    if lagged:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        for tier, e in lagged.items():
            lags = doc["args"]["lags_s"]
            axes[0].plot(lags, [r["aggregate"]["error_mm"] for r in e["lag"]], marker="o", label=f"sim {tier}")
            axes[1].plot(lags, [r["aggregate"]["line_s"] for r in e["lag"]], marker="o", label=f"sim {tier}")
        axes[0].axhline(t["sim"]["error_mm"], color="k", lw=0.8)
        axes[1].axhline(t["sim"]["line_s"], color="k", lw=0.8)
        axes[0].set_ylabel("mean error, positions 1-4 (mm)")
        axes[1].set_ylabel("mean time per line (s)")
        for ax in axes:
            ax.set_xlabel("response lag time constant (s)")
            ax.grid(True, alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "lag.png", dpi=110)
        plt.close(fig)
        names.append("lag.png")

    sens = doc["lab"].get("sensitivity", []) if doc["lab"] else []
    if sens:
        base = doc["lab"]["fit"]["run"]["aggregate"]["error_mm"]
        fig, ax = plt.subplots(figsize=(8, 0.3 * len(sens) + 1.5))
        labels = [f"{s['field']} = {s['value']:g}" for s in sens]
        errors = [s["run"]["aggregate"]["error_mm"] for s in sens]
        ax.barh(range(len(sens)), [e - base for e in errors], left=base, color="tab:blue")
        ax.axvline(base, color="tab:gray", lw=1, label=f"lab preset at v_lab ({base:.2f} mm)")
        ax.axvline(t["lab"]["error_mm"], color="k", lw=1, ls=":", label=f"study ({t['lab']['error_mm']} mm)")
        ax.set_yticks(range(len(sens)), labels, fontsize=8)
        ax.invert_yaxis()
        ax.set_xlabel("mean error, positions 1-4 (mm)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "lab-sensitivity.png", dpi=110)
        plt.close(fig)
        names.append("lab-sensitivity.png")
    return names
