"""Where every output lives in the master's buffers, and the DataFrame made from them.

Real outputs share one float64 buffer, Integer and Boolean outputs one int32
buffer (an fmi2Boolean is a C int); each instance's outputs of one kind are
contiguous, so a single fmi2Get call writes them in place.  The recorded rows
become a DataFrame with a ``time`` column and one ``instance.variable`` column
per output, the units in ``df.attrs["units"]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .system import ResolvedSystem, variable_type, variable_unit

KINDS = ("Real", "Integer", "Boolean")


def buffer_of(kind: str) -> str:
    """The buffer holding signals of an FMI type: "real" for Real, "int" for Integer, Boolean."""
    return "real" if kind == "Real" else "int"


@dataclass(frozen=True)
class Block:
    """One instance's outputs of one kind, slots [start, start + len(vrs)) of its buffer:
    the fmi2Get<kind> call that writes them in place."""

    kind: str
    start: int
    vrs: tuple[int, ...]
    names: tuple[str, ...]

    @property
    def function(self) -> str:
        return f"fmi2Get{self.kind}"


@dataclass(frozen=True)
class Column:
    """One result column: an output, its FMI type, its slot in the buffer of that type."""

    name: str
    kind: str
    slot: int
    unit: str


@dataclass(frozen=True)
class OutputLayout:
    """Slots of every output in the real and int buffers, and the result columns."""

    n_real: int
    n_int: int
    #: the output blocks of each instance, by instance name
    blocks: Mapping[str, tuple[Block, ...]]
    #: in column order: instances as declared, outputs as in the FMU
    columns: tuple[Column, ...]

    def slots(self) -> dict[str, int]:
        """The slot of every output, by ``instance.variable``."""
        return {c.name: c.slot for c in self.columns}


def layout_outputs(rs: ResolvedSystem) -> OutputLayout:
    count = {"real": 0, "int": 0}
    blocks: dict[str, tuple[Block, ...]] = {}
    columns: list[Column] = []
    for c in rs.system.components:
        outputs = rs.outputs(c.name)
        own_blocks = []
        slot: dict[str, int] = {}
        for kind in KINDS:
            own = [v for v in outputs if variable_type(v) == kind]
            if not own:
                continue
            start = count[buffer_of(kind)]
            own_blocks.append(Block(kind, start, tuple(v.valueReference for v in own),
                                    tuple(v.name for v in own)))
            slot.update((v.name, start + i) for i, v in enumerate(own))
            count[buffer_of(kind)] += len(own)
        blocks[c.name] = tuple(own_blocks)
        columns += [Column(f"{c.name}.{v.name}", variable_type(v), slot[v.name], variable_unit(v))
                    for v in outputs if v.name in slot]
    return OutputLayout(count["real"], count["int"], blocks, tuple(columns))


def make_frame(layout: OutputLayout, time: np.ndarray, real: np.ndarray,
               ints: np.ndarray, n_rows: int) -> pd.DataFrame:
    """The first n_rows recorded rows as a DataFrame (copies the data)."""
    data: dict[str, np.ndarray] = {"time": time[:n_rows].copy()}
    for column in layout.columns:
        if column.kind == "Real":
            data[column.name] = real[:n_rows, column.slot].copy()
        elif column.kind == "Boolean":
            data[column.name] = ints[:n_rows, column.slot] != 0
        else:
            data[column.name] = ints[:n_rows, column.slot].copy()
    frame = pd.DataFrame(data)
    frame.attrs["units"] = {"time": "s", **{c.name: c.unit for c in layout.columns}}
    return frame
