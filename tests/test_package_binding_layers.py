"""The bindings' modules (crates/omrctl-py/src) depend one way: each uses only modules
below it in LAYERS, so there is no import circle."""

from __future__ import annotations

import re
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "crates" / "omrctl-py" / "src"

# bottom first; lib.rs (the module itself) sits above every one
LAYERS = [
    "errors",
    "scalar",
    "convert",
    "kinds",
    "model",
    "params",
    "estimator",
    "timed",
    "snapshot",
    "controller",
    "bank",
]

_USE = re.compile(r"\bcrate::([a-z_]+)")


def uses(text: str) -> set[str]:
    """The crate modules a source refers to (`crate::name`), comments included."""
    return set(_USE.findall(text))


def violations(graph: dict[str, set[str]], order: list[str]) -> list[str]:
    """Each arrow that does not point to a lower layer of `order`."""
    rank = {m: i for i, m in enumerate(order)}
    return [f"{m} -> {d}" for m, deps in graph.items() for d in sorted(deps) if d != m and rank[d] >= rank[m]]


def graph() -> dict[str, set[str]]:
    return {m: uses((SRC / f"{m}.rs").read_text(encoding="utf-8")) for m in LAYERS}


def test_every_module_is_in_a_layer() -> None:
    modules = {p.stem for p in SRC.glob("*.rs")} - {"lib"}
    assert modules == set(LAYERS)
    for deps in graph().values():
        assert deps <= set(LAYERS)


def test_every_arrow_points_down() -> None:
    assert violations(graph(), LAYERS) == []


def test_a_circle_is_found() -> None:
    # the check itself: the circle the bindings had (scalar -> snapshot -> scalar) fails it
    g = graph()
    g["scalar"] = g["scalar"] | {"snapshot"}
    assert violations(g, LAYERS) == ["scalar -> snapshot"]
