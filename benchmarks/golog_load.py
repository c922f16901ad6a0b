"""Loading big golog files: the time and the peak memory to load a file that is one long comment,
and a file of clauses (facts and rules), of each size asked for.

    python benchmarks/golog_load.py [--sizes MB ...] [--kinds comments clauses]

Each load runs in a fresh Python process, so that its peak resident memory ("peak_mb", as
getrusage reports it, the interpreter and the text included) is its own; "base_mb" is that process's
memory before the load. "seconds" is the wall-clock time of the load, "cpu_seconds" its processor
time (steadier on a shared machine). The files are written to a temporary directory and removed.
Prints one JSON object, e.g. {"comments_5MB": {"seconds": ..., "cpu_seconds": ..., "peak_mb": ...,
"base_mb": ...}, ...}.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

# Run in the child: loads the file and checks that the clause after the generated text was read.
_LOAD = """
import json, resource, sys, time
from golog.kb import KnowledgeBase
kb = KnowledgeBase()
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
wall, cpu = time.perf_counter(), time.process_time()
kb.load(sys.argv[1])
wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
assert kb.ask("end_of_file_reached"), "the clause after the generated text is missing"
print(json.dumps({"seconds": round(wall, 2), "cpu_seconds": round(cpu, 2),
                  "peak_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024),
                  "base_mb": round(base / 1024)}))
"""


def comment_parts(size: int):
    """One block comment of about ``size`` characters, over many lines."""
    line = "a line of a long comment, with 'quotes', \"strings\", [brackets] and full stops. \n"
    yield "/* "
    for _ in range(size // len(line) + 1):
        yield line
    yield "*/\n"


def clause_parts(size: int):
    """About ``size`` characters of clauses of about 50 characters: facts of two tables and rules
    of fifty recursive predicates, in turn."""
    total, i = 0, 0
    while total < size:
        part = (f"edge(n{i}, n{i + 1}, {i % 97}.5).\n"
                f"label(n{i}, 'Node {i}', \"text {i}\", [a, b, {i}]).\n"
                f"reach_{i % 50}(X, Y) :- edge(X, Z, W), W > 1.0, reach_{i % 50}(Z, Y).\n")
        yield part
        total += len(part)
        i += 1


GENERATORS = {"comments": comment_parts, "clauses": clause_parts}


def measure(kind: str, megabytes: float, directory: Path) -> dict:
    path = directory / f"{kind}_{megabytes:g}MB.golog"
    # Piece by piece, so that this process stays small: a child's peak starts at its parent's.
    with path.open("w") as stream:
        stream.writelines(GENERATORS[kind](int(megabytes * 1_000_000)))
        stream.write("end_of_file_reached.\n")
    try:
        done = subprocess.run([sys.executable, "-c", _LOAD, str(path)], capture_output=True, text=True,
                              cwd=directory)
    finally:
        path.unlink()
    if done.returncode:
        raise SystemExit(f"loading {kind} of {megabytes:g} MB failed:\n{done.stderr}")
    return json.loads(done.stdout)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n\n")[0])
    parser.add_argument("--sizes", type=float, nargs="+", default=[5, 50], metavar="MB",
                        help="file sizes in megabytes (default 5 50)")
    parser.add_argument("--kinds", nargs="+", choices=sorted(GENERATORS), default=["comments", "clauses"],
                        help="what the files hold (default both)")
    options = parser.parse_args(argv)
    results = {}
    with tempfile.TemporaryDirectory(prefix="golog_load.") as directory:
        for kind in options.kinds:
            for megabytes in options.sizes:
                results[f"{kind}_{megabytes:g}MB"] = measure(kind, megabytes, Path(directory))
    print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
