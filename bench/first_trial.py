#!/usr/bin/env python3
"""The runner's first trial (docs/GL.md "The sync test"): how long after
launch `relief run` writes the first trial's row to its log.

    bench/first_trial.py [--relief build/release/relief]
                         [--protocol protocols/roughness-2afc.toml]
                         [--runs 3] [-- EXTRA RELIEF RUN FLAGS]

Each run starts `relief run PROTOCOL --observer ... --data TMP --simulate
psychometric:alpha=0.05,beta=2,realtime=false` (answers at once) plus the
extra flags (for example --windowed, --allow-unsynced, --assume-refresh),
watches the data folder every 5 ms, and stops the process once a trial row
is on disk. It needs a display: under Xvfb, `xvfb-run -a -s "-screen 0
1920x1080x24" bench/first_trial.py -- --allow-unsynced` (Xvfb's swaps do not
block, so its display fails the sync test). Prints each run's time and the
median.
"""
import argparse
import glob
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time


def first_row_seconds(relief, protocol, extra, data):
    observer = 'B%d' % (int(time.time() * 1000) % 1000000)
    t0 = time.monotonic()
    p = subprocess.Popen(
        [relief, 'run', protocol, '--observer', observer, '--data', data,
         '--simulate', 'psychometric:alpha=0.05,beta=2,realtime=false'] +
        extra, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    pattern = os.path.join(data, 'sub-' + observer, 'ses-*', 'beh',
                           '*_beh.tsv')
    try:
        while p.poll() is None:
            for log in glob.glob(pattern):
                with open(log) as f:
                    if len(f.read().splitlines()) >= 2:  # header and a row
                        return time.monotonic() - t0
            time.sleep(0.005)
    finally:
        if p.poll() is None:
            p.kill()
        p.wait()
    err = p.stderr.read().decode(errors='replace').strip().splitlines()
    sys.exit('relief run ended (status %d) before a trial row: %s' %
             (p.returncode, err[-1] if err else 'no message'))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--relief', default='build/release/relief')
    parser.add_argument('--protocol',
                        default='protocols/roughness-2afc.toml')
    parser.add_argument('--runs', type=int, default=3)
    parser.add_argument('extra', nargs='*',
                        help='more relief run flags (after --)')
    args = parser.parse_args()
    if args.runs < 1:
        sys.exit('--runs must be at least 1')
    times = []
    for run in range(args.runs):
        data = tempfile.mkdtemp(prefix='relief-first-trial-')
        try:
            times.append(first_row_seconds(args.relief, args.protocol,
                                           args.extra, data))
        finally:
            shutil.rmtree(data, ignore_errors=True)
        print('run %d: first trial row after %.3f s' % (run + 1, times[-1]))
    print('median of %d: %.3f s' % (len(times), statistics.median(times)))


if __name__ == '__main__':
    main()
