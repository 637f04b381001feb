#!/usr/bin/env python3
"""Summarises relief_cost_bench's JSON output as the Markdown tables of
docs/PERFORMANCE.md "Cost ratios" (standard library only).

    bench/cost_summary.py cost.json
"""
import json
import re
import sys

ISA = {"0": "scalar", "1": "avx2", "2": "avx512"}


def fields(name):
    """'BM_X/a/isa:2/theta:40/...' -> ('BM_X', ['a'], {'isa': '2', ...})."""
    parts = name.split("/")
    plain, named = [], {}
    for p in parts[1:]:
        if ":" in p:
            k, v = p.split(":", 1)
            named[k] = v
        else:
            plain.append(p)
    return parts[0], plain, named


def threads(v):
    return "all" if v == "0" else v


def main(path):
    with open(path) as f:
        data = json.load(f)
    ctx = data.get("context", {})
    print(f"machine: {ctx.get('host_name', '?')}, {ctx.get('num_cpus', '?')} "
          f"CPUs at {ctx.get('mhz_per_cpu', '?')} MHz, best ISA "
          f"{ctx.get('best_isa', '?')}; load at start "
          f"{ctx.get('loadavg_at_start', '?')}; {ctx.get('date', '')}")
    print()
    # With --benchmark_repetitions, the median of the repetitions (of each
    # counter); otherwise the single run.
    medians = [b for b in data["benchmarks"]
               if b.get("run_type") == "aggregate"
               and b.get("aggregate_name") == "median"]
    for b in medians:
        b["name"] = b.get("run_name", b["name"])
    have = {b["name"] for b in medians}
    rows = medians + [b for b in data["benchmarks"]
                      if b.get("run_type", "iteration") == "iteration"
                      and b.get("run_name", b["name"]) not in have]
    errors = [b for b in rows if b.get("error_occurred")]

    ratio = {}
    for b in rows:
        base, plain, named = fields(b["name"])
        if base == "BM_Ratio25D" and not b.get("error_occurred"):
            key = (plain[0], ISA[named["isa"]], threads(named["threads"]),
                   int(named["theta"]))
            ratio[key] = b
    if ratio:
        print("2.5d / diffuse (medians of interleaved renders; "
              "best-iteration ratio in brackets; diffuse ns/pixel)")
        print()
        thetas = sorted({k[3] for k in ratio})
        print("| object | isa | threads | " +
              " | ".join(f"θ = {t}°" for t in thetas) + " |")
        print("|---|---|---|" + "---|" * len(thetas))
        for obj in ("plane", "cylinder"):
            for isa in ("scalar", "avx2", "avx512"):
                for th in ("1", "all"):
                    cells = []
                    for t in thetas:
                        b = ratio.get((obj, isa, th, t))
                        if not b:
                            cells.append("–")
                            continue
                        r = b["ratio"]
                        mark = "**" if r > 1.05 else ""
                        cells.append(f"{mark}{r:.3f}{mark} ({b['ratio_best']:.3f};"
                                     f" {b['diffuse_ns_per_pixel']:.3f})")
                    if any(c != "–" for c in cells):
                        print(f"| {obj} | {isa} | {th} | " +
                              " | ".join(cells) + " |")
        print()

    render = [b for b in rows if b["name"].startswith("BM_Render/")]
    if render:
        print("CPU renderer, 1024² cylinder, ns per pixel")
        print()
        print("| mode | threads | θ | ns/pixel | isa |")
        print("|---|---|---|---|---|")
        for b in render:
            _, plain, named = fields(b["name"])
            print(f"| {plain[0]} | {threads(named['threads'])} | "
                  f"{named['theta']}° | {b['ns_per_pixel'] * 1e9:.3f} | "
                  f"{b.get('label', '')} |")
        print()

    shadow = [b for b in rows if b["name"].startswith("BM_ShadowSpeedup/")]
    if shadow:
        print("Shadows, 1024² field, one sample per pixel, one thread")
        print()
        print("| preset | θ | brute ns/sample | fast ns/sample | speed-up |")
        print("|---|---|---|---|---|")
        for b in shadow:
            _, plain, named = fields(b["name"])
            print(f"| {plain[0]} | {named['theta']}° | "
                  f"{b['brute_ns_per_sample']:.1f} | "
                  f"{b['fast_ns_per_sample']:.1f} | {b['speedup']:.1f}× |")
        print()

    fits = [b for b in rows if re.match(r"BM_(Fit|Bootstrap1000)/", b["name"])]
    if fits:
        print("Analysis (2,016 trials)")
        print()
        print("| benchmark | time |")
        print("|---|---|")
        for b in fits:
            print(f"| {b['name']} | {b['real_time']:.1f} {b['time_unit']} |")
        print()

    gl_ratio = {}
    for b in rows:
        base, plain, named = fields(b["name"])
        if base == "BM_GlRatio25D" and not b.get("error_occurred"):
            gl_ratio[(named["object"], int(named["theta"]))] = b
    if gl_ratio:
        label = next(iter(gl_ratio.values())).get("label", "")
        print("GL 2.5d / diffuse, 1024², interleaved frames: `ratio` "
              "(diffuse ns/pixel in brackets), then the wall-clock "
              "(glFinish) and timer-query ratios")
        print()
        print(f"GL: {label}")
        print()
        thetas = sorted({k[1] for k in gl_ratio})
        print("| object | clock | " +
              " | ".join(f"θ = {t}°" for t in thetas) + " |")
        print("|---|---|" + "---|" * len(thetas))
        for obj in ("plane", "cylinder"):
            if not any((obj, t) in gl_ratio for t in thetas):
                continue
            for clock, key in (("ratio", "ratio"), ("wall", "ratio_wall"),
                               ("timer queries", "ratio_gpu")):
                cells = []
                for t in thetas:
                    b = gl_ratio.get((obj, t))
                    if not b:
                        cells.append("–")
                        continue
                    r = b[key]
                    mark = "**" if r > 1.05 and key == "ratio" else ""
                    cell = f"{mark}{r:.3f}{mark}"
                    if key == "ratio":
                        cell += f" ({b['diffuse_ns_per_pixel']:.2f})"
                    cells.append(cell)
                print(f"| {obj} | {clock} | " + " | ".join(cells) + " |")
        if any(b.get("timer_queries_valid", 1) == 0
               for b in gl_ratio.values()):
            print()
            print("Software rasterizer: `ratio` is from process CPU time; "
                  "the timer-query row does not measure the rendering.")
        print()

    gl_frame = [b for b in rows if b["name"].startswith("BM_GlFrame/")
                and not b.get("error_occurred")]
    if gl_frame:
        print("GL frame, 1024², ns per pixel (medians over frames)")
        print()
        print("| mode | object | θ | wall (glFinish) | process CPU | "
              "timer queries | ms per frame (wall) |")
        print("|---|---|---|---|---|---|---|")
        for b in gl_frame:
            _, plain, named = fields(b["name"])
            valid = b.get("timer_queries_valid", 1)
            gpu = f"{b['gpu_ns_per_pixel']:.3f}" + ("" if valid else " (n/m)")
            print(f"| {plain[0]} | {named['object']} | {named['theta']}° | "
                  f"{b['wall_ns_per_pixel']:.3f} | "
                  f"{b['cpu_ns_per_pixel']:.3f} | {gpu} | "
                  f"{b['wall_ns_per_pixel'] * 1024 * 1024 / 1e6:.1f} |")
        if any(b.get("timer_queries_valid", 1) == 0 for b in gl_frame):
            print()
            print("n/m: not meaningful (software rasterizer).")
        print()

    stim = [b for b in rows if re.match(r"BM_Stimuli(Throughput|Rerun)/",
                                        b["name"])
            and not b.get("error_occurred")]
    if stim:
        print("relief stimuli, in process (GenerateStimuli, all cores)")
        print()
        print("| benchmark | stimuli | rendered | time per call | "
              "stimuli/s | ns/pixel |")
        print("|---|---|---|---|---|---|")
        for b in stim:
            ns = b.get("ns_per_pixel")
            ns = f"{ns * 1e9:.1f}" if ns is not None else "–"
            print(f"| {b['name']} | {b['stimuli']:.0f} | "
                  f"{b['rendered']:.0f} | {b['real_time']:.2f} "
                  f"{b['time_unit']} | {b['stimuli_per_second']:.0f} | "
                  f"{ns} |")
        print()

    if errors:
        print("Not measured in this run:")
        print()
        for b in errors:
            print(f"- {b['name']}: {b.get('error_message', '')}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
