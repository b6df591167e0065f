"""The snapshot's keys come from the core's state table (``for_each_state!``)."""

from __future__ import annotations

import numpy as np

import omrctl


def _stepped(dtype: str) -> omrctl.Controller:
    c = omrctl.Controller(omrctl.Params.paper(1), dtype=dtype)
    for k in range(3):
        c.step(0.001 * k, [0.1, 0.1, 0.1], [0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.2, 0.0], [-0.08, 0.0, 0.0])
    return c


def test_schema_names_every_key_of_to_dict_in_order() -> None:
    for dtype in ("float64", "float32"):
        d = _stepped(dtype).snapshot().to_dict()
        assert [name for name, _, _ in omrctl.Snapshot.schema()] == list(d)


def test_schema_kinds_match_the_values() -> None:
    d = _stepped("float64").snapshot().to_dict()
    shapes = {"mat6x3": (6, 3), "mat_nb": (45, 3), "vec3": (3,), "scalar": ()}
    for name, kind, doc in omrctl.Snapshot.schema():
        assert doc
        if kind in shapes:
            assert np.shape(d[name]) == shapes[kind], name
        else:
            assert isinstance(d[name], (int, float)), name


def test_every_table_value_round_trips_and_is_checked() -> None:
    snap = _stepped("float64").snapshot()
    d = snap.to_dict()
    assert omrctl.Snapshot.from_dict(d) == snap
    for name, kind, _ in omrctl.Snapshot.schema():
        if kind in ("time", "crc"):
            continue
        changed = dict(d)
        value = np.array(d[name], dtype=np.float64) if kind != "count" else d[name]
        changed[name] = value + 1
        # every value of the table enters the checksum: changing one is refused
        try:
            omrctl.Snapshot.from_dict(changed)
        except ValueError as e:
            assert "checksum" in str(e)
        else:
            raise AssertionError(f"{name} is not covered by the checksum")
        del changed["checksum"]
        assert omrctl.Snapshot.from_dict(changed) != snap, name
