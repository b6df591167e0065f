"""The step's cost from Python in two builds of the bindings, measured in one run.

    python benches/compare_builds.py --python A=/path/to/venv-a/bin/python \\
        --python B=/path/to/venv-b/bin/python [--repeats 21] [--target-ms 25]

Each interpreter (a virtual environment with its own build of ``omrctl``) runs the
single-controller benches of ``benches/compare_python.py`` (``Controller.step`` with
lists, tuples and arrays, float32, ``step_into``) and two bank sizes in a worker process.
The workers' samples are interleaved (A, B, B, A, ...), so a change in the machine's load
hits both builds alike, and every block does the same number of calls in both builds.
Prints the median µs per call of each bench in each build and the ratio B / A.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
BANK_SIZES = (16, 256)


def worker() -> int:
    """Runs in each interpreter: answers "names", "calibrate T", "sample NUMBERS" lines."""
    sys.path.insert(0, str(HERE))
    from compare_python import bank_inputs, recorded_inputs, single_benches, stepping

    import omrctl

    rows = recorded_inputs()
    params = omrctl.Params.paper(1)
    benches = [b for b in single_benches(rows, params) if not b.name.startswith("Numpy")]
    for n in BANK_SIZES:
        inputs = bank_inputs(rows, n)
        benches.append(stepping(f"ControllerBank.step N={n}", omrctl.ControllerBank(params, n=n).step, inputs, n))
    for line in sys.stdin:
        cmd, _, arg = line.strip().partition(" ")
        if cmd == "names":
            reply: Any = [b.name for b in benches]
        elif cmd == "calibrate":
            for b in benches:
                b.calibrate(float(arg))
            reply = [b.number for b in benches]
        elif cmd == "sample":
            numbers = json.loads(arg)
            reply = [b.block(k) / k for b, k in zip(benches, numbers, strict=True)]
        else:
            return 0
        print(json.dumps(reply), flush=True)
    return 0


class Worker:
    def __init__(self, label: str, python: str) -> None:
        self.label = label
        self.proc = subprocess.Popen(
            [python, str(Path(__file__).resolve()), "--worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )

    def ask(self, line: str) -> Any:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self) -> None:
        self.ask_quit()

    def ask_quit(self) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write("quit\n")
        self.proc.stdin.close()
        self.proc.wait(timeout=60)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--python", action="append", default=[], metavar="LABEL=PATH", help="an interpreter (twice)")
    ap.add_argument("--repeats", type=int, default=21)
    ap.add_argument("--target-ms", type=float, default=25.0, help="time per timed block")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker()
    if len(args.python) != 2:
        ap.error("give --python twice: LABEL=PATH of each build's interpreter")
    workers = [Worker(*spec.split("=", 1)) for spec in args.python]
    names = workers[0].ask("names")
    if workers[1].ask("names") != names:
        ap.error("the two builds run different benches")
    numbers = workers[0].ask(f"calibrate {args.target_ms / 1e3}")
    workers[1].ask(f"calibrate {args.target_ms / 1e3}")  # warm-up; the first build's numbers are used
    samples: dict[str, list[list[float]]] = {w.label: [] for w in workers}
    for r in range(args.repeats):
        order = workers if r % 2 == 0 else workers[::-1]
        for w in order:
            samples[w.label].append(w.ask(f"sample {json.dumps(numbers)}"))
    for w in workers:
        w.close()
    a, b = (w.label for w in workers)
    print(f"median µs per call over {args.repeats} interleaved repeats (bank: per call of N rows)")
    print(f"{'bench':<46} {a:>10} {b:>10} {'ratio ' + b + '/' + a:>12}")
    for i, name in enumerate(names):
        ma = statistics.median(s[i] for s in samples[a]) * 1e6
        mb = statistics.median(s[i] for s in samples[b]) * 1e6
        print(f"{name:<46} {ma:>10.3f} {mb:>10.3f} {mb / ma:>12.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
