#!/usr/bin/env python3
"""Whole jobs, relief against its NumPy + Pillow peer (docs/PERFORMANCE.md
"Whole jobs"): times whole processes, interleaved in one run, and prints a
Markdown table of medians with each side's per-stage breakdown.

    bench/whole_job.py [--relief build/release/relief] [--sizes 1024,4096]
                       [--repetitions 5] [--work DIR] [--json OUT.json]
                       [--before OLD_RELIEF]

Needs Debian's python3-numpy and python3-pil (run it with the python3 that
has them). The jobs, on an 8-bit gray photograph-like texture of each size
(seeded 1/f noise with grain and a skewed tone curve, generated once into
--work; texels above twice the median included, as real photographs have):

  render   relief render --texture T --mode 2.5d --s 0.09 --theta 40
           --out OUT.png (the plane contract, no statistics), against
           bench/peer_numpy.py render
  stimuli  relief stimuli --grid 'mode=2.5d;s=0.09;theta=20,40,60,75'
           --texture T --out DIR --force --quiet (four images and their
           statistics), against bench/peer_numpy.py stimuli
  startup  relief --help, against python3 -c 'import numpy, PIL.Image'
           (the start-up footprint that memory per pixel is counted above)

Each process gets RELIEF_TIMING=1 and reports its stages on stderr
(relief-timing lines: stage, calls, wall ms, CPU ms); a relief without them
(an older build) just shows none. Per process: wall time, CPU time (user +
system, from os.wait4) and peak RSS. Every image relief wrote is compared with
the peer's, gray level by gray level (the peer computes in double precision
from the equation; relief through binary16 tables, within 0.09/255, so a
pixel may differ by one level where the exact value is near a half-level).

--before OLD_RELIEF adds a third side, another relief executable (e.g. a
copy of an earlier build) run on the same jobs, interleaved with the other
two, and checks that its images equal relief's pixel for pixel.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from PIL import Image

HERE = os.path.dirname(os.path.abspath(__file__))
PEER = os.path.join(HERE, "peer_numpy.py")
THETAS = "20,40,60,75"
S = "0.09"


def photo_like(n, seed=20070801):
    """An n x n 8-bit texture with natural-image statistics: amplitude
    spectrum 1/f (power 1/f^2), fine grain, a skewed tone curve."""
    rng = np.random.default_rng(seed + n)
    fy = np.fft.fftfreq(n)[:, None]
    fx = np.fft.rfftfreq(n)[None, :]
    f = np.hypot(fx, fy)
    f[0, 0] = 1.0
    spec = (rng.standard_normal(f.shape) +
            1j * rng.standard_normal(f.shape)) / f
    spec[0, 0] = 0.0
    img = np.fft.irfft2(spec, s=(n, n))
    img = (img - img.mean()) / img.std()
    img += 0.35 * rng.standard_normal((n, n))
    v = (1.0 / (1.0 + np.exp(-1.2 * img))) ** 1.6
    return np.clip(np.rint(255.0 * v), 0, 255).astype(np.uint8)


def texture(work, n):
    path = os.path.join(work, "photo-%d.png" % n)
    if not os.path.exists(path):
        Image.fromarray(photo_like(n), "L").save(path)
    return path


# Measures one process from a small helper interpreter: a child's peak RSS
# (ru_maxrss) starts at its parent's resident size when it is spawned, so
# spawning from this process, which holds NumPy and the textures, would
# inflate it.
RUNNER = r"""
import json, os, sys, time
err = sys.argv[1]
acts = [(os.POSIX_SPAWN_OPEN, 1, os.devnull, os.O_WRONLY, 0),
        (os.POSIX_SPAWN_OPEN, 2, err, os.O_WRONLY | os.O_CREAT | os.O_TRUNC,
         0o600)]
start = time.perf_counter()
pid = os.posix_spawnp(sys.argv[2], sys.argv[2:], os.environ,
                      file_actions=acts)
_, status, ru = os.wait4(pid, 0)
wall = time.perf_counter() - start
print(json.dumps([wall, ru.ru_utime + ru.ru_stime, ru.ru_maxrss * 1024,
                  os.waitstatus_to_exitcode(status)]))
"""


def run(cmd, env):
    """(wall s, cpu s, peak RSS bytes, stages) of one whole process."""
    with tempfile.NamedTemporaryFile(suffix=".err") as err:
        helper = subprocess.run([sys.executable, "-S", "-c", RUNNER, err.name] +
                                cmd, env=env, capture_output=True, text=True,
                                check=True)
        wall, cpu, rss, code = json.loads(helper.stdout)
        with open(err.name, errors="replace") as f:
            text = f.read()
    if code != 0:
        sys.exit("failed (%d): %s\n%s" % (code, " ".join(cmd), text))
    stages = {}
    for line in text.splitlines():
        f = line.split("\t")
        if len(f) == 5 and f[0] == "relief-timing":
            # "-": not measured (the start-up's wall time).
            stages[f[1]] = (float(f[3]) if f[3] != "-" else 0.0, float(f[4]))
    if "total" in stages:  # start-up wall: what came before the origin
        stages["startup"] = (1e3 * wall - stages["total"][0],
                             stages.get("startup", (0, 0))[1])
        known = [v for k, v in stages.items()
                 if k not in ("startup", "total", "other")]
        stages["other"] = (stages["total"][0] - sum(w for w, _ in known),
                           stages["total"][1] - sum(c for _, c in known))
    return wall, cpu, rss, stages


def compare(a_path, b_path):
    """(max |difference| in gray levels, pixels that differ, pixels)."""
    a = np.asarray(Image.open(a_path), dtype=np.int64)
    b = np.asarray(Image.open(b_path), dtype=np.int64)
    if a.shape != b.shape:
        sys.exit("%s and %s differ in size" % (a_path, b_path))
    d = np.abs(a - b)
    return int(d.max()), int(np.count_nonzero(d)), d.size


def relief_stimuli_files(out):
    """theta -> file, from relief stimuli's manifest."""
    with open(os.path.join(out, "manifest.tsv")) as f:
        rows = [line.rstrip("\n").split("\t") for line in f
                if not line.startswith("#")]
    head = rows[0]
    ti, fi = head.index("theta_deg"), head.index("file")
    return {float(r[ti]): os.path.join(out, r[fi]) for r in rows[1:]}


def relief_commands(relief, work, sizes, tag):
    """(job, n) -> (command, output) of one relief executable."""
    out = {("startup", 0): ([relief, "--help"], None)}
    for n in sizes:
        tex = texture(work, n)
        r_out = os.path.join(work, "%s-%d.png" % (tag, n))
        out[("render", n)] = (
            [relief, "render", "--texture", tex, "--mode", "2.5d", "--s", S,
             "--theta", "40", "--out", r_out], r_out)
        r_dir = os.path.join(work, "%s-stimuli-%d" % (tag, n))
        out[("stimuli", n)] = (
            [relief, "stimuli", "--grid",
             "mode=2.5d;s=%s;theta=%s" % (S, THETAS), "--texture", tex,
             "--out", r_dir, "--force", "--quiet"], r_dir)
    return out


def jobs(relief, work, sizes):
    out = []
    py = sys.executable
    mine = relief_commands(relief, work, sizes, "relief")
    out.append(("startup", 0, mine[("startup", 0)][0],
                [py, "-c", "import numpy, PIL.Image"], None))
    for n in sizes:
        tex = texture(work, n)
        r_cmd, r_out = mine[("render", n)]
        p_out = os.path.join(work, "peer-%d.png" % n)
        out.append(("render", n, r_cmd,
                    [py, PEER, "render", tex, p_out, "--s", S, "--theta",
                     "40"], ("render", r_out, p_out)))
        r_cmd, r_dir = mine[("stimuli", n)]
        p_dir = os.path.join(work, "peer-stimuli-%d" % n)
        out.append(("stimuli", n, r_cmd,
                    [py, PEER, "stimuli", tex, p_dir, "--s", S, "--theta",
                     THETAS], ("stimuli", r_dir, p_dir)))
    return out


def same_images(kind, a, b):
    """Whether relief's images at a equal those at b, pixel for pixel."""
    if kind == "render":
        pairs = [(a, b)]
    else:
        fa, fb = relief_stimuli_files(a), relief_stimuli_files(b)
        pairs = [(fa[t], fb[t]) for t in fa]
    return all(compare(x, y)[1] == 0 for x, y in pairs)


def check(kind, a, b):
    if kind == "render":
        return [compare(a, b)]
    files = relief_stimuli_files(a)
    return [compare(files[float(t)], os.path.join(b, "theta-%s.png" % t))
            for t in THETAS.split(",")]


def med(xs):
    return statistics.median(xs) if xs else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--relief", default="build/release/relief")
    ap.add_argument("--sizes", default="1024,4096")
    ap.add_argument("--repetitions", type=int, default=5)
    ap.add_argument("--work", help="folder for textures and outputs "
                    "(default: a temporary one, removed at the end)")
    ap.add_argument("--json", help="also write every measurement here")
    ap.add_argument("--before", help="another relief executable, run as a "
                    "third side ('before')")
    a = ap.parse_args()
    sizes = [int(x) for x in a.sizes.split(",")]
    work = a.work or tempfile.mkdtemp(prefix="whole-job-")
    os.makedirs(work, exist_ok=True)
    relief = os.path.abspath(a.relief)
    env = dict(os.environ, RELIEF_TIMING="1")
    todo = jobs(relief, work, sizes)
    before = (relief_commands(os.path.abspath(a.before), work, sizes,
                              "before") if a.before else {})
    all_sides = ["relief", "peer"] + (["before"] if before else [])
    load0 = os.getloadavg()[0]
    runs = {}  # (job, n, side) -> list of (wall, cpu, rss, stages)
    diffs = {}
    same = {}  # (job, n) -> relief's images equal before's
    for rep in range(a.repetitions):
        for job, n, r_cmd, p_cmd, chk in todo:
            sides = [("relief", r_cmd), ("peer", p_cmd)]
            if before:
                sides.append(("before", before[(job, n)][0]))
            if rep % 2:
                sides.reverse()  # alternate who goes first
            for side, cmd in sides:
                runs.setdefault((job, n, side), []).append(run(cmd, env))
            if chk and rep == 0:
                diffs[(job, n)] = check(*chk)
                if before:
                    same[(job, n)] = same_images(chk[0], chk[1],
                                                 before[(job, n)][1])
    load1 = os.getloadavg()[0]

    foot = {s: med([r[2] for r in runs[("startup", 0, s)]])
            for s in all_sides}
    print("load average %.1f at the start, %.1f at the end; %d repetitions, "
          "medians; relief = %s" % (load0, load1, a.repetitions, relief))
    print()
    print("| job | side | wall s | CPU s | peak RSS MB | B/pixel above "
          "start-up | peer/relief CPU | peer/relief wall | images |")
    print("|---|---|---|---|---|---|---|---|---|")
    for job, n, _, _, chk in todo:
        for side in all_sides:
            rs = runs[(job, n, side)]
            wall, cpu, rss = (med([r[i] for r in rs]) for i in range(3))
            per = "%.1f" % ((rss - foot[side]) / (n * n)) if n else "-"
            ratio_c = ratio_w = img = ""
            if side == "before":
                pc = med([r[1] for r in runs[(job, n, "peer")]])
                pw = med([r[0] for r in runs[(job, n, "peer")]])
                ratio_c, ratio_w = "%.2f" % (pc / cpu), "%.2f" % (pw / wall)
                if chk:
                    img = ("relief's images identical" if same[(job, n)]
                           else "**relief's images differ**")
            if side == "relief":
                pc = med([r[1] for r in runs[(job, n, "peer")]])
                pw = med([r[0] for r in runs[(job, n, "peer")]])
                ratio_c, ratio_w = "%.2f" % (pc / cpu), "%.2f" % (pw / wall)
                if chk:
                    d = diffs[(job, n)]
                    img = "max %d level, %d of %d px differ" % (
                        max(x[0] for x in d), sum(x[1] for x in d),
                        sum(x[2] for x in d))
            print("| %s %s | %s | %.3f | %.3f | %.1f | %s | %s | %s | %s |" % (
                job, "%d²" % n if n else "", side, wall, cpu, rss / 1e6, per,
                ratio_c, ratio_w, img))
    print()
    names = ["startup", "load", "geometry", "tables", "render", "statistics",
             "encode", "write", "encode+write", "other", "total"]
    print("Stages, wall ms / CPU ms (medians). startup: CPU until the "
          "process's own clock starts (the dynamic loader; for the peer the "
          "interpreter and the imports), wall: the process's wall time "
          "before it. tables: relief's per-texture fiducial and A/B tables. "
          "encode+write: relief stimuli's image files. other: total minus "
          "the stages above (for relief render: encoding and writing the "
          "image, which image_io.cc does not mark yet, and parsing).")
    print()
    print("| job | side | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    for job, n, _, _, _ in todo:
        for side in all_sides:
            rs = runs[(job, n, side)]
            cells = []
            for name in names:
                w = [r[3][name][0] for r in rs if name in r[3]]
                c = [r[3][name][1] for r in rs if name in r[3]]
                cells.append("%.1f / %.1f" % (med(w), med(c)) if w else "-")
            print("| %s %s | %s | %s |" % (job, "%d²" % n if n else "", side,
                                           " | ".join(cells)))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"load": [load0, load1],
                       "runs": {"%s/%d/%s" % k: v for k, v in runs.items()},
                       "diffs": {"%s/%d" % k: v for k, v in diffs.items()},
                       "same_as_before": {"%s/%d" % k: v
                                          for k, v in same.items()}},
                      f, indent=1)
    if not a.work:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
