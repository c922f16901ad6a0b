"""Fast Downward (from the `up-fast-downward` package), run as subprocesses to compare with ours.

Used by the benchmarks and the cross-checking tests; the library never imports it. Fast Downward
is GPL: we run it, we copy nothing of it.
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path


@dataclass
class DownwardRun:
    """What one Fast Downward search printed."""

    config: str
    output: str  # standard output and error, as far as it got
    timed_out: bool = False

    def number(self, pattern: str, kind=float, last: bool = False):
        """The value of the (first, or `last`) match of `pattern` in the output, or None."""
        found = re.findall(pattern, self.output)
        return kind(found[-1 if last else 0]) if found else None

    @property
    def cost(self) -> float | None:
        return self.number(r"Plan cost: ([\d.]+)")

    @property
    def expanded(self) -> int | None:
        return self.number(r"Expanded (\d+) state", int, last=True)

    @property
    def f_bound(self) -> int | None:
        """The largest f layer reached (Fast Downward prints each new one)."""
        bounds = [int(b) for b in re.findall(r"f = (\d+)", self.output)]
        return max(bounds) if bounds else None


def binary() -> Path | None:
    """The Fast Downward search binary, or None where `up-fast-downward` is not installed."""
    try:
        import up_fast_downward
    except ImportError:
        return None
    path = Path(up_fast_downward.__file__).parent / "downward" / "builds" / "release" / "bin"
    return path / "downward" if (path / "downward").exists() else None


def run(
    domain: Path,
    problem: Path,
    configs: tuple[str, ...] = ("astar(lmcut())",),
    timeout: float | None = None,
) -> DownwardRun:
    """Translate the PDDL task and search with the first of `configs` whose features it has (its
    LM-cut lacks the axioms the translator makes of ADL conditions). Raises RuntimeError when
    Fast Downward is missing or its translator fails."""
    search = binary()
    if search is None:
        raise RuntimeError("Fast Downward is not installed (pip install up-fast-downward)")
    with tempfile.TemporaryDirectory() as work:
        sas = Path(work) / "output.sas"
        translate = subprocess.run(
            [sys.executable, "-m", "fast_downward.translate", str(domain), str(problem),
             "--sas-file", str(sas)],
            cwd=work,
            capture_output=True,
            text=True,
            check=False,
        )
        if translate.returncode != 0:
            raise RuntimeError(f"Fast Downward's translator: {translate.stderr.strip()[-300:]}")
        for config in configs:
            with open(sas) as stdin:
                try:
                    done = subprocess.run(
                        [str(search), "--search", config],
                        stdin=stdin,
                        cwd=work,
                        capture_output=True,
                        text=True,
                        timeout=timeout,
                        check=False,
                    )
                except subprocess.TimeoutExpired as stop:
                    return DownwardRun(config, (stop.stdout or b"").decode(errors="replace"), True)
            result = DownwardRun(config, done.stdout + done.stderr)
            if "unsupported feature" not in result.output:
                break
    return result
