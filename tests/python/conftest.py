"""Shared fixtures of the relief module's tests: the `relief` executable of
the same build tree, to compare the module with the commands."""

import os
import subprocess

import pytest

BINARY_DIR = os.environ.get("RELIEF_BINARY_DIR", "")
SOURCE_DIR = os.environ.get(
    "RELIEF_SOURCE_DIR",
    os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))


class Cli:
    """Runs `relief ARGS...`; returns (exit status, stdout, stderr)."""

    def __init__(self, path):
        self.path = path

    def __call__(self, *args, cwd=None):
        p = subprocess.run([self.path, *map(str, args)], capture_output=True,
                           text=True, cwd=cwd)
        return p.returncode, p.stdout, p.stderr

    def ok(self, *args, cwd=None):
        rc, out, err = self(*args, cwd=cwd)
        assert rc == 0, f"relief {' '.join(map(str, args))}: {rc}\n{err}"
        return out

    def error(self, *args, cwd=None):
        """The one-line message of a command that fails with status 2,
        without its "relief <command>: " prefix."""
        rc, out, err = self(*args, cwd=cwd)
        assert rc == 2, f"relief {' '.join(map(str, args))}: {rc}\n{err}"
        lines = err.strip().splitlines()
        prefix = f"relief {args[0]}: "
        return [l[len(prefix):] if l.startswith(prefix) else l for l in lines]


@pytest.fixture(scope="session")
def cli():
    path = os.path.join(BINARY_DIR, "relief")
    if not os.access(path, os.X_OK):
        pytest.fail(f"no relief executable at {path} (set RELIEF_BINARY_DIR)")
    return Cli(path)


@pytest.fixture(scope="session")
def source_dir():
    return SOURCE_DIR
