"""Wall time and real-time factor of the MuJoCo plant: ``python -m omrctl.studies.mujoco_bench``.

Times, as the median of ``--repeat`` runs of ``--duration`` simulated seconds at
``--rate`` Hz (one robot):

* ``plant``: MujocoPlant.advance alone, under a fixed voltage pattern;
* ``closed loop``: omrctl.simulate with the paper's Case 1 controller on the MuJoCo
  plant (what a user runs);
* ``closed loop, plant (11)``: the same loop on the paper's own plant, for scale.

The real-time factor is simulated seconds per wall second.  The machine, the Python
and the MuJoCo version are printed with the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

from ..core.defaults import RATE_HZ, RUN_SECONDS

__all__ = ["machine", "main", "run"]


def machine() -> str:
    """CPU model and count, OS, Python."""
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} CPUs, {platform.system()} {platform.release()}, Python {platform.python_version()}"


def _median_wall(fn: Callable[[], None], repeat: int) -> float:
    walls = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
    return float(statistics.median(walls))


def run(duration: float = RUN_SECONDS, rate_hz: float = RATE_HZ, repeat: int = 3) -> dict[str, Any]:
    """The three timings (see the module docstring) as a dict."""
    from .._omrctl import Controller, Params
    from ..core.defaults import PAPER_XI0
    from ..loop import simulate
    from ..world.mujoco import require_mujoco
    from ..world.mujoco.plant import MujocoPlant
    from ..world.plant import Plant

    mujoco = require_mujoco()  # after omrctl.world.mujoco has chosen the GL backend

    steps = round(duration * rate_hz)
    dt = 1.0 / rate_hz
    xi0 = PAPER_XI0

    def plant_only() -> None:
        p = MujocoPlant()
        p.reset(xi0)
        for _ in range(steps):
            p.advance((3.0, -2.0, 1.0), dt)

    def closed(plant_factory: Callable[[], Any]) -> Callable[[], None]:
        def go() -> None:
            simulate(
                Controller(Params.paper(1)),
                plant=plant_factory(),
                xi0=xi0,
                duration=duration,
                rate_hz=rate_hz,
                progress=False,
            )

        return go

    rows = {
        "plant": _median_wall(plant_only, repeat),
        "closed loop": _median_wall(closed(lambda: MujocoPlant().single()), repeat),
        "closed loop, plant (11)": _median_wall(closed(Plant), repeat),
    }
    return {
        "machine": machine(),
        "mujoco": str(mujoco.__version__),
        "duration_s": duration,
        "rate_hz": rate_hz,
        "repeat": repeat,
        "wall_s": rows,
        "real_time_factor": {k: duration / v for k, v in rows.items()},
    }


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m omrctl.studies.mujoco_bench", description=__doc__.split("\n")[0])
    ap.add_argument(
        "--duration", type=float, default=RUN_SECONDS, help=f"simulated seconds per run (default {RUN_SECONDS:g})"
    )
    ap.add_argument("--rate", type=float, default=RATE_HZ, help=f"control rate in Hz (default {RATE_HZ:g})")
    ap.add_argument("--repeat", type=int, default=3, help="runs per timing; the median is reported (default 3)")
    ap.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = ap.parse_args(argv)
    if args.duration <= 0 or args.rate <= 0 or args.repeat < 1:
        ap.error("--duration and --rate must be > 0, --repeat >= 1")
    res = run(args.duration, args.rate, args.repeat)
    print(f"machine: {res['machine']}")
    print(f"mujoco {res['mujoco']}; {args.duration:g} s at {args.rate:g} Hz, one robot, median of {args.repeat}")
    for name, wall in res["wall_s"].items():
        print(f"  {name:<24} {wall:7.2f} s wall   real-time factor {res['real_time_factor'][name]:7.1f}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(res, fh, indent=2)
            fh.write("\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
