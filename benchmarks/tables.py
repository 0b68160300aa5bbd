"""The one markdown table formatter of armgym's reports (benchmarks, baselines, speed, sweeps)."""

from __future__ import annotations

from collections.abc import Sequence


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[object]], left: int = 1) -> str:
    """A GitHub markdown table of ``rows`` (cells formatted with ``str``) under ``header``; the
    first ``left`` columns are left-aligned (labels), the others right-aligned (numbers)."""
    if any(len(r) != len(header) for r in rows):
        raise ValueError(f"every row needs {len(header)} cells (the header's)")
    align = ["---" if i < left else "---:" for i in range(len(header))]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(align) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)
