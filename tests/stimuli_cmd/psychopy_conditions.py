#!/usr/bin/env python3
"""Reads conditions files the way PsychoPy Builder's loop does.

PsychoPy's data.importConditions reads a .csv with pandas (UTF-8, a BOM
allowed, ',' separated, '.' decimals), drops columns without a name, and
refuses a file whose parameter names (the header) are missing, begin with a
digit or hold anything but letters, digits and underscores; empty cells
become None. This script applies the same rules, with pandas, to each file
named on the command line and prints, as JSON, the list of rows (dicts) for
each file; it exits 1 with a message for a file PsychoPy would refuse.
"""
import json
import math
import re
import sys

import pandas as pd


def read_conditions(path):
    table = pd.read_csv(path, encoding="utf-8-sig", sep=",", decimal=".")
    unnamed = table.columns.to_series().str.contains("^Unnamed: ")
    table = table.loc[:, ~unnamed]
    names = list(table.columns)
    for name in names:
        if not name or name[0].isdigit() or re.search(r"\W", name):
            raise ValueError(f"{path}: parameter name {name!r} is not valid")
    if len(set(names)) != len(names):
        raise ValueError(f"{path}: parameter names are not unique")
    rows = []
    for record in table.to_dict("records"):
        rows.append({k: (None if isinstance(v, float) and math.isnan(v) else v)
                     for k, v in record.items()})
    return rows


def main():
    out = {}
    try:
        for path in sys.argv[1:]:
            out[path] = read_conditions(path)
    except (ValueError, pd.errors.ParserError) as e:
        print(e, file=sys.stderr)
        return 1
    json.dump(out, sys.stdout, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main())
