#!/usr/bin/env python3
"""Lists the longest C++ functions of the tree, to keep functions short.

Usage:
  scripts/function_lengths.py [--min N] [--all] [PATH ...]

PATH is a .cc/.h file or a folder searched recursively (default: the library
and application folders base, stimuli, protocols, analysis, app, bench and
python; tests and build trees are skipped). The script prints every function
of at least N lines (default 80), longest first, as "LINES  FILE:LINE  NAME",
then a summary line: how many functions were found and how many are >= 80
and >= 150 lines. --all prints every function.

How it counts: a heuristic brace matcher, not a compiler. Comments, string,
character and raw-string literals and preprocessor lines are blanked; then a
'{' opened at namespace or class scope whose header (the text since the last
';', '{' or '}') holds a '(' starts a function, which ends at its matching
'}'. A function's length runs from the line of its name to the line of its
closing brace, both included; lambdas and local classes count as part of the
function that holds them, and member functions defined inside a class body
are found as functions of their own. Constructor initialiser lists with
braces ("x_{1}") are recognised. Macro-generated functions and unusual
syntax may be missed or mis-named, so treat the output as a guide.
"""

import argparse
import os
import re
import signal
import sys

DEFAULT_DIRS = ["base", "stimuli", "protocols", "analysis", "app", "bench",
                "python"]
SKIP_DIRS = {"build", "tests", ".git", "third_party", "node_modules"}
EXTENSIONS = (".cc", ".h", ".cpp", ".hpp", ".inc")
CONTAINER_RE = re.compile(
    r"(^|[^\w])(namespace|class|struct|union|enum|extern\s+\"C\")([^\w]|$)")


def blank_source(text):
    """Returns `text` with comments, literals and preprocessor lines replaced
    by spaces (newlines kept, so line numbers stay right)."""
    out = []
    i, n = 0, len(text)
    at_line_start = True
    while i < n:
        c = text[i]
        if at_line_start and c == "#":
            # A preprocessor directive, with backslash continuations.
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" \n")
                    i += 2
                    continue
                out.append(" ")
                i += 1
            continue
        if c == "\n":
            out.append(c)
            i += 1
            at_line_start = True
            continue
        if c in " \t":
            out.append(c)
            i += 1
            continue
        at_line_start = False
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                out.append(" ")
                i += 1
            continue
        if text.startswith("/*", i):
            end = text.find("*/", i + 2)
            end = n if end < 0 else end + 2
            out.append(re.sub(r"[^\n]", " ", text[i:end]))
            i = end
            continue
        m = re.match(r'(?:u8|u|U|L)?R"([^()\\\s]{0,16})\(', text[i:i + 40])
        if m and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            close = ")" + m.group(1) + '"'
            end = text.find(close, i + m.end())
            end = n if end < 0 else end + len(close)
            out.append(re.sub(r"[^\n]", " ", text[i:end]))
            i = end
            continue
        if c == '"' or (c == "'" and not (i > 0 and text[i - 1].isalnum())):
            # A string or character literal (not a digit separator 1'000).
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
            continue
        out.append(c)
        i += 1
    return "".join(out)


def function_name(header):
    """The name in a function header such as 'Status Foo::Bar(int x) const'."""
    depth = 0
    for k, ch in enumerate(header):
        if ch == "(":
            if depth == 0:
                before = header[:k].rstrip()
                m = re.search(r"(operator\s*(\(\)|[^\w\s(]+)|~?[\w:]+)$",
                              before)
                if m and not before.endswith("]"):
                    return m.group(1).strip()
                m = re.search(r"(\w+)\s*=\s*\[[^\]]*\]$", before)
                return (m.group(1) + " (lambda)") if m else "(lambda)"
            depth += 1
        elif ch == ")":
            depth -= 1
    return "?"


def find_functions(text):
    """Yields (first_line, last_line, name) for each function in `text`."""
    src = blank_source(text)
    n = len(src)
    line_starts = [0] + [m.end() for m in re.finditer("\n", src)]

    def line_of(pos):
        lo, hi = 0, len(line_starts) - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if line_starts[mid] <= pos:
                lo = mid
            else:
                hi = mid - 1
        return lo + 1

    def matching_brace(pos):
        depth = 0
        for k in range(pos, n):
            if src[k] == "{":
                depth += 1
            elif src[k] == "}":
                depth -= 1
                if depth == 0:
                    return k
        return n - 1

    # Scopes: True for a container (file, namespace, class), False for any
    # other brace (enum, initialiser) whose inside is skipped.
    stack = [True]
    header_start = 0
    i = 0
    while i < n:
        c = src[i]
        if c in ";}":
            if c == "}" and len(stack) > 1:
                stack.pop()
            header_start = i + 1
        elif c == "{":
            header = src[header_start:i]
            flat = " ".join(header.split())
            if not stack[-1]:
                end = matching_brace(i)
                i = end + 1
                header_start = i
                continue
            in_init_list = re.search(r"\)\s*(noexcept\s*)?:(?!:)", flat)
            if in_init_list and re.search(r"[\w>]\s*$", flat) and not \
                    re.search(r"\)\s*(const|noexcept|override|final)?\s*$",
                              flat):
                # "x_{value}" inside a constructor's initialiser list.
                i = matching_brace(i) + 1
                continue
            if "(" in flat and not CONTAINER_RE.search(flat.split("(")[0]) \
                    and not re.search(r"=\s*$", flat):
                end = matching_brace(i)
                name = function_name(flat)
                name_pos = header_start + len(header) - len(header.lstrip())
                m = re.search(re.escape(name.split(" ")[0]) + r"\s*\(",
                              header) if name != "?" else None
                if m:
                    name_pos = header_start + m.start()
                yield line_of(name_pos), line_of(end), name
                i = end + 1
                header_start = i
                continue
            is_container = bool(CONTAINER_RE.search(flat)) and not \
                re.search(r"(^|[^\w])enum([^\w]|$)", flat)
            stack.append(is_container)
            header_start = i + 1
        i += 1


def source_files(paths):
    for path in paths:
        if os.path.isfile(path):
            yield path
            continue
        for root, dirs, files in os.walk(path):
            dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS)
            for f in sorted(files):
                if f.endswith(EXTENSIONS):
                    yield os.path.join(root, f)


def main():
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # quiet under "| head"
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("paths", nargs="*", help="files or folders")
    parser.add_argument("--min", type=int, default=80,
                        help="list functions of at least this many lines")
    parser.add_argument("--all", action="store_true",
                        help="list every function")
    args = parser.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    paths = args.paths or [os.path.join(root, d) for d in DEFAULT_DIRS
                           if os.path.isdir(os.path.join(root, d))]
    found = []
    for path in source_files(paths):
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read()
        shown = os.path.relpath(path, root) if path.startswith(root) else path
        for first, last, name in find_functions(text):
            found.append((last - first + 1, shown, first, name))
    found.sort(key=lambda r: (-r[0], r[1], r[2]))
    for length, path, line, name in found:
        if args.all or length >= args.min:
            print(f"{length:5d}  {path}:{line}  {name}")
    at80 = sum(1 for r in found if r[0] >= 80)
    at150 = sum(1 for r in found if r[0] >= 150)
    print(f"{len(found)} functions; {at80} of >= 80 lines, {at150} of >= 150")
    return 0


if __name__ == "__main__":
    sys.exit(main())
