"""A benchmark run next to its stored reference (``benchmarks/reference/<name>.json``).

Shared by the benchmarks that keep a reference: one table of this run, the reference and their
ratio, and ``--save`` to store this run as the new reference.
"""

from __future__ import annotations

import json
from pathlib import Path


def report(result: dict, reference: Path, save: bool) -> None:
    """Print ``result`` next to ``reference`` (ratio for numbers both have); store it if ``save``."""
    ref = json.loads(reference.read_text()) if reference.is_file() else {}
    width = max(len("measure"), *(len(k) for k in result))
    print(f"{'measure':{width}s} {'this run':>12s} {'reference':>12s} {'ratio':>7s}")
    for key, val in result.items():
        if isinstance(val, float) and isinstance(ref.get(key), (int, float)) and ref[key]:
            print(f"{key:{width}s} {val:12.2f} {ref[key]:12.2f} {val / ref[key]:7.2f}")
        else:
            shown = f"{val:12.2f}" if isinstance(val, float) else f"{val!s:>12s}"
            print(f"{key:{width}s} {shown} {ref.get(key, '-')!s:>12s}")
    if save:
        reference.write_text(json.dumps(result, indent=1) + "\n")
        print(f"saved {reference}")
