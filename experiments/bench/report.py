"""The benchmark's report: bench.md and the printed table."""

from __future__ import annotations

import sys

from .config import MAX_SHIFT, PAPER_TABLE1_X1E3, SHIFT_GAIN
from .measurement import row_of
from .sections import render_cartesian, render_rhythmic


def fmt_e(v) -> str:
    return "-" if v is None else f"{v:.3e}"


def fmt_ms(v) -> str:
    return "-" if v is None else f"{v * 1e3:.3f}"


def render_markdown(report: dict) -> str:
    cfg = report["config"]
    res = report["results"]
    names = [m for m, d in report["methods"].items() if d["available"]]
    lines = [
        "# DMP benchmark",
        "",
        f"Created {report['created']} on {report['environment']['platform']} "
        f"(Python {report['environment']['python']}, numpy {report['environment']['numpy']}, "
        f"{report['environment']['cpu_count']} CPUs). Mode: {'quick' if cfg['quick'] else 'full'}, "
        f"repeats = {cfg['repeats']} (medians after one warm-up). Load average at start/end: "
        f"{report['environment'].get('loadavg_at_start')} / {report['environment'].get('loadavg_at_end')}; "
        f"OPENBLAS_NUM_THREADS={report['environment']['env'].get('OPENBLAS_NUM_THREADS')}.",
        "",
        f"Data: minimum jerk 0 -> 1, P = {cfg['n_samples']} samples over {cfg['duration_s']} s.",
        "",
    ]
    if report["skipped"]:
        lines += ["Skipped peers:", ""]
        for n, s in report["skipped"].items():
            lines.append(f"- `{n}`: {s['reason']}")
        lines.append("")
    lines += [
        "## Reproduction MSE (D = 1)",
        "",
        "Raw MSE on the training grid. Shift s: best integer sample shift in "
        f"[-{MAX_SHIFT}, {MAX_SHIFT}] (s < 0: output leads the demonstration by -s samples); "
        f"'SHIFTED' when s != 0 reduces the MSE at least {SHIFT_GAIN:g}x. "
        "Paper: Table I read as MSE x 1e-3.",
        "",
        "| N | method | MSE | best s | MSE at best s | flag | paper |",
        "|---|---|---|---|---|---|---|",
    ]
    for n in cfg["kernels"]:
        for m in names:
            r = row_of(res, m, n, 1)
            if r is None:
                continue
            key = "dmpplus" if m.startswith("dmpplus") else ("dmp" if m == "dmp" else None)
            paper = PAPER_TABLE1_X1E3.get(n, {}).get(key) if key else None
            paper_s = "-" if paper is None else f"{paper * 1e-3:.3e}"
            if "error" in r:
                lines.append(f"| {n} | {m} | error: {r['error']} | | | | {paper_s} |")
                continue
            a = r["alignment"]
            flag = "SHIFTED" if a["shifted"] else ""
            if flag and a["at_search_edge"]:
                flag += " (edge of search)"
            lines.append(
                f"| {n} | {m} | {fmt_e(r['mse'])} | {a['best_shift']:+d} | "
                f"{fmt_e(a['mse_best_shift'])} | {flag} | {paper_s} |"
            )
    summ = report.get("alignment_summary", {})
    if summ:
        lines += ["", "Time alignment per method:", ""]
        for m, e in summ.items():
            lines.append(f"- `{m}`: {e['verdict']}")
    lines += [
        "",
        "## Time (median, ms)",
        "",
        "| D | N | method | fit | rollout |",
        "|---|---|---|---|---|",
    ]
    keys = sorted({(r["n_dims"], r["n_kernels"]) for r in res})
    for d, n in keys:
        for m in names:
            r = row_of(res, m, n, d)
            if r is None or "error" in r:
                continue
            lines.append(f"| {d} | {n} | {m} | {fmt_ms(r['fit_median_s'])} | {fmt_ms(r['rollout_median_s'])} |")
    if report["speed_ratios"]:
        lines += [
            "",
            "## Speed ratio movement_primitives / ours (> 1: ours faster)",
            "",
            "| D | N | ours | fit | rollout | fit+rollout |",
            "|---|---|---|---|---|---|",
        ]
        for s in report["speed_ratios"]:
            lines.append(
                f"| {s['n_dims']} | {s['n_kernels']} | {s['ours']} | {s['fit_ratio']:.2f} | "
                f"{s['rollout_ratio']:.2f} | {s['total_ratio']:.2f} |"
            )
    if report["scale"]:
        lines += [
            "",
            "## Scale (child process)",
            "",
            "| method | P | D | N | fit s | rollout s | total s | peak RSS MB | RSS increase MB | tracemalloc peak MB | MSE |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for s in report["scale"]:
            if "error" in s:
                lines.append(
                    f"| {s['method']} | {s['n_samples']} | {s['n_dims']} | {s['n_kernels']} | error: {s['error']} |"
                    " | | | | | |"
                )
                continue
            lines.append(
                f"| {s['method']} | {s['n_samples']} | {s['n_dims']} | {s['n_kernels']} | {s['fit_s']:.3f} | "
                f"{s['rollout_s']:.3f} | {s['total_s']:.3f} | {s['peak_rss_mb']:.1f} | {s['rss_increase_mb']:.1f} | "
                f"{s['tracemalloc_peak_mb']:.1f} | {fmt_e(s['mse'])} |"
            )
    if report.get("cartesian"):
        lines += [""] + render_cartesian(report["cartesian"])
    if report.get("rhythmic"):
        lines += [""] + render_rhythmic(report["rhythmic"])
    lines += ["", "## Method parameters", ""]
    settings = report.get("our_model_settings", {})
    for m, d in report["methods"].items():
        ver = d.get("version") or "?"
        status = "" if d["available"] else " (skipped)"
        params = ", ".join(f"{k}={v}" for k, v in d["params"].items())
        if m in settings:
            params += "; defaults: " + ", ".join(f"{k}={v}" for k, v in settings[m].items())
        note = f" -- {d['notes']}" if d.get("notes") else ""
        lines.append(f"- `{m}` ({d['library']} {ver}){status}: {params}{note}")
    lines.append("")
    return "\n".join(lines)


def print_table(report: dict, file=None) -> None:
    """The benchmark's table as text on ``file`` (default: the current ``sys.stdout``)."""
    file = sys.stdout if file is None else file
    res = report["results"]
    names = [m for m, d in report["methods"].items() if d["available"]]
    w = max([len(n) for n in names] + [6])
    print(f"\n{'D':>2} {'N':>3}  {'method':<{w}}  {'MSE':>10}  {'shift':>5}  {'MSE@shift':>10}  "
          f"{'fit ms':>9}  {'roll ms':>9}", file=file)
    keys = sorted({(r["n_dims"], r["n_kernels"]) for r in res})
    for d, n in keys:
        for m in names:
            r = row_of(res, m, n, d)
            if r is None:
                continue
            if "error" in r:
                print(f"{d:>2} {n:>3}  {m:<{w}}  ERROR {r['error']}", file=file)
                continue
            a = r.get("alignment")
            sh = f"{a['best_shift']:+d}" if a else "-"
            flag = " SHIFTED" if a and a["shifted"] else ""
            if flag and a["at_search_edge"]:
                flag += " (edge)"
            print(
                f"{d:>2} {n:>3}  {m:<{w}}  {r['mse']:10.3e}  {sh:>5}  "
                f"{fmt_e(a['mse_best_shift']) if a else '-':>10}  "
                f"{r['fit_median_s'] * 1e3:9.3f}  {r['rollout_median_s'] * 1e3:9.3f}{flag}",
                file=file,
            )
    summ = report.get("alignment_summary", {})
    if summ:
        print("\ntime alignment:", file=file)
        for m, e in summ.items():
            print(f"  {m:<{w}}  {e['verdict']}", file=file)
    if report["speed_ratios"]:
        print("\nspeed ratio movement_primitives/ours (>1: ours faster)", file=file)
        for s in report["speed_ratios"]:
            print(
                f"  D={s['n_dims']} N={s['n_kernels']:>2} {s['ours']:<15} fit x{s['fit_ratio']:.2f}  "
                f"rollout x{s['rollout_ratio']:.2f}  total x{s['total_ratio']:.2f}",
                file=file,
            )
    for s in report["scale"]:
        if "error" in s:
            print(f"\nscale {s['method']}: ERROR {s['error']}", file=file)
        else:
            print(
                f"\nscale {s['method']}: P={s['n_samples']} D={s['n_dims']} N={s['n_kernels']} "
                f"fit {s['fit_s']:.3f} s, rollout {s['rollout_s']:.3f} s, peak RSS {s['peak_rss_mb']:.1f} MB "
                f"(+{s['rss_increase_mb']:.1f}), tracemalloc peak {s['tracemalloc_peak_mb']:.1f} MB, "
                f"MSE {s['mse']:.3e}",
                file=file,
            )
    for n, s in report["skipped"].items():
        print(f"skipped {n}: {s['reason']}", file=file)

