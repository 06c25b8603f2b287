"""Functions of vtgym/ and agents/ longer than a limit (default 120 lines), longest first.

    python benchmarks/function_lengths.py [--limit 120]

Prints each as ``lines  path  name`` and their count; the house rule (issue 32) is none
above 120 lines but the measured hot loops, each with a comment saying why it stays whole.
"""

from __future__ import annotations

import argparse
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def long_functions(limit: int = 120, roots=("vtgym", "agents")) -> list[tuple[int, str, str]]:
    rows = []
    for root in roots:
        for path in sorted((ROOT / root).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    n = node.end_lineno - node.lineno + 1
                    if n > limit:
                        rows.append((n, str(path.relative_to(ROOT)), node.name))
    return sorted(rows, reverse=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limit", type=int, default=120)
    rows = long_functions(ap.parse_args().limit)
    for n, path, name in rows:
        print(f"{n:5d}  {path}  {name}")
    print(f"{len(rows)} function(s) above the limit")


if __name__ == "__main__":
    main()
