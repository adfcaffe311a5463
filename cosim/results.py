"""Where every output lives in the master's buffers, and the DataFrame made from them.

Real outputs share one float64 buffer, Integer and Boolean outputs one int32
buffer (an fmi2Boolean is a C int); each instance's outputs of one kind are
contiguous, so a single fmi2Get call writes them in place.  The recorded rows
become a DataFrame with a ``time`` column and one ``instance.variable`` column
per output, the units in ``df.attrs["units"]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .system import ResolvedSystem, variable_type, variable_unit

KINDS = ("Real", "Integer", "Boolean")


@dataclass(frozen=True)
class Block:
    """One instance's outputs of one kind: slots [start, start + len(vrs)) of its buffer."""

    kind: str
    start: int
    vrs: tuple[int, ...]
    names: tuple[str, ...]


@dataclass
class OutputLayout:
    """Slots of every output in the real and int buffers, and the result columns."""

    n_real: int = 0
    n_int: int = 0
    blocks: dict[str, list[Block]] = field(default_factory=dict)
    #: (column, kind, slot) in column order: instances as declared, outputs as in the FMU.
    columns: list[tuple[str, str, int]] = field(default_factory=list)
    units: dict[str, str] = field(default_factory=dict)
    slots: dict[str, tuple[str, int]] = field(default_factory=dict)

    def slot(self, instance: str, variable: str) -> tuple[str, int]:
        """(buffer kind "real" or "int", slot) of an output."""
        return self.slots[f"{instance}.{variable}"]


def layout_outputs(rs: ResolvedSystem) -> OutputLayout:
    layout = OutputLayout()
    for c in rs.system.components:
        outputs = rs.outputs(c.name)
        blocks = []
        for kind in KINDS:
            own = [v for v in outputs if variable_type(v) == kind]
            if not own:
                continue
            start = layout.n_real if kind == "Real" else layout.n_int
            blocks.append(Block(kind, start, tuple(v.valueReference for v in own),
                                tuple(v.name for v in own)))
            for i, v in enumerate(own):
                column = f"{c.name}.{v.name}"
                layout.slots[column] = ("real" if kind == "Real" else "int", start + i)
                layout.units[column] = variable_unit(v)
            if kind == "Real":
                layout.n_real += len(own)
            else:
                layout.n_int += len(own)
        layout.blocks[c.name] = blocks
        for v in outputs:
            column = f"{c.name}.{v.name}"
            if column in layout.slots:
                layout.columns.append((column, variable_type(v), layout.slots[column][1]))
    return layout


def make_frame(layout: OutputLayout, time: np.ndarray, real: np.ndarray,
               ints: np.ndarray, n_rows: int) -> pd.DataFrame:
    """The first n_rows recorded rows as a DataFrame (copies the data)."""
    data: dict[str, np.ndarray] = {"time": time[:n_rows].copy()}
    for column, kind, slot in layout.columns:
        if kind == "Real":
            data[column] = real[:n_rows, slot].copy()
        elif kind == "Boolean":
            data[column] = ints[:n_rows, slot] != 0
        else:
            data[column] = ints[:n_rows, slot].copy()
    frame = pd.DataFrame(data)
    frame.attrs["units"] = {"time": "s", **{col: layout.units[col] for col, _, _ in layout.columns}}
    return frame
