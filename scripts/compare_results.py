#!/usr/bin/env python3
"""Compare two results.json files number by number (relative tolerance); exit 1 on a difference.

Usage: python scripts/compare_results.py A.json B.json [--rtol 1e-12]

Used to check that a restructuring changed no result (docs/architecture.md):
every number of A must equal B's within ``rtol`` relative (absolute for
zeros; ledger residuals, rounding noise around 0, within 1e-6 J), every string
and key must be the same.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

#: Ledger residuals (an identity that is 0 up to rounding) are compared absolutely [J].
RESIDUAL_ATOL_J = 1e-6


def differences(a: Any, b: Any, rtol: float, path: str = "") -> list[str]:
    """Human-readable differences between two JSON values."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = [f"{path}.{k}: only in A" for k in a.keys() - b.keys()]
        out += [f"{path}.{k}: only in B" for k in b.keys() - a.keys()]
        for k in a.keys() & b.keys():
            out += differences(a[k], b[k], rtol, f"{path}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: lengths {len(a)} != {len(b)}"]
        return [
            d
            for i, (x, y) in enumerate(zip(a, b, strict=True))
            for d in differences(x, y, rtol, f"{path}[{i}]")
        ]
    if isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, int | float):
        return [] if a == b else [f"{path}: {a!r} != {b!r}"]
    if not isinstance(b, int | float):
        return [f"{path}: {a!r} != {b!r}"]
    scale = max(abs(a), abs(b))
    if path.endswith("residual_J"):  # rounding noise of an identity that is 0: absolute
        return [] if abs(a - b) <= RESIDUAL_ATOL_J else [f"{path}: {a!r} != {b!r} (absolute)"]
    if math.isclose(a, b, rel_tol=rtol, abs_tol=rtol if scale == 0 else 0.0):
        return []
    return [f"{path}: {a!r} != {b!r} (rel {abs(a - b) / scale:.2e})"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument("--rtol", type=float, default=1e-12)
    args = parser.parse_args(argv)
    try:
        a, b = (json.loads(p.read_text(encoding="utf-8")) for p in (args.a, args.b))
    except (OSError, ValueError) as exc:
        print(f"compare_results: error: {exc}", file=sys.stderr)
        return 2
    diff = differences(a, b, args.rtol)
    for d in diff[:50]:
        print(d)
    print(f"{len(diff)} difference(s) at rtol {args.rtol:g}")
    return 1 if diff else 0


if __name__ == "__main__":
    sys.exit(main())
