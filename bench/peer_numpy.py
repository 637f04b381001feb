#!/usr/bin/env python3
"""The peer of bench/whole_job.py: the 2.5D plane render of docs/STIMULI.md
written as a new user would with NumPy and Pillow (Debian's python3-numpy and
python3-pil), in double precision straight from the paper's equation:

    Delta(t) = s sign(t - m) acos(clamp((t - m) / m, -1, 1)),  m = median(t)
    t'       = clamp(t cos(theta - Delta(t)), 0, 1),  pixel = round(255 t')

on an 8-bit gray texture, pixel (x, y) = texel (x, y) (the plane contract).

    peer_numpy.py render TEXTURE OUT.png --s 0.09 --theta 40
    peer_numpy.py stimuli TEXTURE OUTDIR --s 0.09 --theta 20,40,60,75

`stimuli` renders one image per angle into OUTDIR/theta-<deg>.png and prints
the statistics relief stimuli computes (p5, p50, p95 with numpy's linear
interpolation, mean, population sd, contrast, blackshot at 2/255) as TSV on
stdout. With RELIEF_TIMING=1 it prints the same stage lines as relief
(docs/PERFORMANCE.md "Whole jobs") to stderr.
"""
import os
import sys
import time

import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

_T_IMPORTED = time.perf_counter()
_C_IMPORTED = time.process_time()  # CPU of the process so far
_STAGES = {}
_TIMING = os.environ.get("RELIEF_TIMING", "") not in ("", "0")


class Stage:
    """Adds the wall and CPU time of a `with` block to a named stage."""

    def __init__(self, name):
        self.name = name

    def __enter__(self):
        self.w = time.perf_counter()
        self.c = time.process_time()

    def __exit__(self, *exc):
        calls, wall, cpu = _STAGES.get(self.name, (0, 0.0, 0.0))
        _STAGES[self.name] = (calls + 1, wall + time.perf_counter() - self.w,
                              cpu + time.process_time() - self.c)


def report():
    """The stage lines: start-up is the interpreter and the imports (CPU
    time until the imports were done; its wall time is what the whole
    process took beyond `total`, which counts from there to here)."""
    if not _TIMING:
        return
    lines = ["relief-timing\tstartup\t1\t-\t%.3f" % (1e3 * _C_IMPORTED)]
    for name, (calls, wall, cpu) in _STAGES.items():
        lines.append("relief-timing\t%s\t%d\t%.3f\t%.3f" %
                     (name, calls, 1e3 * wall, 1e3 * cpu))
    lines.append("relief-timing\ttotal\t1\t%.3f\t%.3f" %
                 (1e3 * (time.perf_counter() - _T_IMPORTED),
                  1e3 * (time.process_time() - _C_IMPORTED)))
    sys.stderr.write("\n".join(lines) + "\n")


def load(path):
    with Stage("load"):
        t = np.asarray(Image.open(path).convert("L"), dtype=np.float64) / 255.0
        m = float(np.median(t))
    return t, m


def shade(t, m, s, theta_deg):
    with Stage("render"):
        d = np.clip((t - m) / m, -1.0, 1.0)
        delta = s * np.sign(t - m) * np.arccos(d)
        out = np.clip(t * np.cos(np.radians(theta_deg) - delta), 0.0, 1.0)
    return out


def statistics(v):
    with Stage("statistics"):
        p5, p50, p95 = np.percentile(v, [5, 50, 95])
        row = {
            "pixels": v.size, "mean": float(v.mean()), "sd": float(v.std()),
            "p5": p5, "p50": p50, "p95": p95,
            "contrast": (p95 - p5) / (2 * p50) if p50 > 0 else float("nan"),
            "blackshot": float(np.count_nonzero(v <= 2.0 / 255.0)) / v.size,
        }
    return row


def write(out, path):
    with Stage("encode"):
        image = Image.fromarray(np.rint(255.0 * out).astype(np.uint8), "L")
    with Stage("write"):  # Pillow encodes while it writes
        image.save(path)


def main(argv):
    if len(argv) < 3 or argv[0] not in ("render", "stimuli"):
        sys.stderr.write(__doc__)
        return 2
    cmd, texture, out = argv[0], argv[1], argv[2]
    opts = dict(zip(argv[3::2], argv[4::2]))
    s = float(opts.get("--s", "0.09"))
    t, m = load(texture)
    if cmd == "render":
        write(shade(t, m, s, float(opts.get("--theta", "40"))), out)
    else:
        os.makedirs(out, exist_ok=True)
        keys = ["pixels", "mean", "sd", "p5", "p50", "p95", "contrast",
                "blackshot"]
        print("theta_deg\t" + "\t".join(keys))
        for theta in opts.get("--theta", "40").split(","):
            v = shade(t, m, s, float(theta))
            row = statistics(v)
            write(v, os.path.join(out, "theta-%s.png" % theta))
            print(theta + "\t" + "\t".join("%.17g" % row[k] for k in keys))
    report()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
