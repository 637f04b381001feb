#!/usr/bin/env python3
"""relief.render from Python against the same C++ calls, in one run
(docs/PERFORMANCE.md "Python").

    PYTHONPATH=build/release/python /usr/bin/python3 bench/python_render_bench.py \
        [--size 1024] [--reps 15] [--rounds 5] [--threads 0] [--harness PATH]

The texture is a SIZE x SIZE float64 array (a seeded smooth noise field).
For each mode (diffuse, 2.5d) and each of two cases -- `array`: a render of
the array itself (the texture is built from it, its median found, then the
render), `texture`: a render of a texture built once (relief.load_texture)
-- it times relief.render and the C++ harness (bench/python_render_harness.cc,
the same library calls), alternating ROUNDS times so that both see the same
machine, and prints the medians and the ratio Python / C++ (target <= 1.2).
It also checks that the images are equal and that no output copy was made.
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import relief


def texture_array(size):
    rng = np.random.default_rng(2007)
    spectrum = np.fft.rfft2(rng.standard_normal((size, size)))
    fy = np.fft.fftfreq(size)[:, None]
    fx = np.fft.rfftfreq(size)[None, :]
    field = np.fft.irfft2(spectrum * np.exp(-(fx**2 + fy**2) * (size / 16.0) ** 2), s=(size, size))
    field = (field - field.min()) / (field.max() - field.min())
    return np.ascontiguousarray(field, dtype=np.float64)


def time_python(call, reps):
    call()  # warm-up, as the harness does
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=1024)
    parser.add_argument("--reps", type=int, default=15)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--threads", type=int, default=0)
    here = os.path.dirname(os.path.abspath(__file__))
    parser.add_argument("--harness", default=os.path.join(
        here, "..", "build", "release", "bench", "python_render_harness"))
    args = parser.parse_args()

    array = texture_array(args.size)
    texture = relief.load_texture(array)
    with tempfile.TemporaryDirectory() as tmp:
        raw = os.path.join(tmp, "texture.f64")
        array.tofile(raw)
        print(f"relief {relief.__version__}, {args.size}x{args.size} float64 texture, "
              f"threads={args.threads}, {args.rounds} rounds x {args.reps} calls, "
              f"{os.cpu_count()} CPUs")
        print(f"{'mode':8} {'case':8} {'python ms':>10} {'c++ ms':>10} {'ratio':>7}")
        worst = 0.0
        for mode in ("diffuse", "2.5d"):
            r = relief.render(array, mode=mode, threads=args.threads)
            assert not r.image.flags.owndata, "the image was copied"
            np.testing.assert_array_equal(
                r.image, relief.render(texture, mode=mode, threads=args.threads).image)
            py = {"array": [], "texture": []}
            cc = {"array": [], "texture": []}
            for _ in range(args.rounds):
                out = subprocess.run(
                    [args.harness, raw, str(args.size), str(args.size), str(args.reps),
                     mode, str(args.threads)], check=True, capture_output=True,
                    text=True).stdout
                for line in out.splitlines():
                    case, seconds = line.split()
                    cc[case].append(float(seconds))
                py["array"].append(time_python(
                    lambda: relief.render(array, mode=mode, threads=args.threads), args.reps))
                py["texture"].append(time_python(
                    lambda: relief.render(texture, mode=mode, threads=args.threads), args.reps))
            for case in ("array", "texture"):
                p, c = statistics.median(py[case]), statistics.median(cc[case])
                worst = max(worst, p / c)
                print(f"{mode:8} {case:8} {p * 1e3:10.3f} {c * 1e3:10.3f} {p / c:7.3f}")
        print(f"worst ratio {worst:.3f} (target <= 1.2)")
        # What the binding itself costs: a 1 x 1 texture, the render
        # negligible (per call, medians of the same rounds).
        tiny = np.full((1, 1), 0.5)
        tiny_raw = os.path.join(tmp, "tiny.f64")
        tiny.tofile(tiny_raw)
        tiny_texture = relief.load_texture(tiny)
        py_tiny, cc_tiny = [], []
        for _ in range(args.rounds):
            out = subprocess.run([args.harness, tiny_raw, "1", "1", "2001", "2.5d", "1"],
                                 check=True, capture_output=True, text=True).stdout
            cc_tiny.append(float(out.splitlines()[1].split()[1]))
            py_tiny.append(time_python(
                lambda: relief.render(tiny_texture, mode="2.5d", threads=1), 2001))
        p, c = statistics.median(py_tiny), statistics.median(cc_tiny)
        print(f"per-call cost of a 1x1 render: python {p * 1e6:.1f} us, c++ {c * 1e6:.1f} us "
              f"(binding overhead {max(p - c, 0) * 1e6:.1f} us)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
