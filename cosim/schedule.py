"""The order in which a fixed-step master steps the components, and which
connections it delays, derived from the connection graph alone.

- A connection whose source is stepped before its target is Gauss-Seidel:
  the target's input over the step [t, t+h] is the source's output at t+h,
  fresh from the source's doStep of the same macro step.
- A loop cannot be ordered: some connection on it is *cut*, i.e. delayed by
  one step (the target sees the source's output at t, the previous
  communication point).  The cuts are chosen deterministically:

  1. a connection of an instance to itself is always cut;
  2. the preferred cuts the user named, in the order given, each only while
     it still lies on a loop (so naming all four brake-torque connections of
     a controller cuts all four, naming a connection on no loop cuts nothing);
  3. the loops left are cut at the fewest connections: for each strongly
     connected group of instances, the order with the fewest backward
     connections (exact for up to 12 instances in a group, a greedy
     heuristic beyond), ties going to the order closest to the order the
     components were declared in; its backward connections are the cuts.

  The components are then stepped in a topological order of the uncut
  connections, ties again in declaration order.

That is Gauss-Seidel coupling, the master's default.  With Jacobi coupling
(:func:`plan_system` with ``coupling="jacobi"``) every connection is delayed
and the components are stepped in declaration order (which then does not
change the results); the preferred cuts play no part.
"""

from __future__ import annotations

import heapq
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from .system import Connection, System

#: Largest strongly connected group ordered exactly (2**n subsets).
EXACT_LIMIT = 12

Coupling = Literal["gauss-seidel", "jacobi"]
#: The coupling schemes of the master (see vsensor.cosim.master).
COUPLINGS: tuple[Coupling, ...] = ("gauss-seidel", "jacobi")


@dataclass(frozen=True)
class Schedule:
    """Stepping order and the split of the connections into Gauss-Seidel and delayed."""

    order: tuple[str, ...]
    gauss_seidel: tuple[Connection, ...]
    delayed: tuple[Connection, ...]

    def describe(self) -> str:
        lines = [f"step order: {', '.join(self.order)}"]
        lines.append("delayed by one step: " + (", ".join(map(str, self.delayed)) or "none"))
        return "\n".join(lines)


def _reaches(edges: Sequence[Connection], start: str, goal: str) -> bool:
    succ: dict[str, set[str]] = defaultdict(set)
    for c in edges:
        succ[c.source.instance].add(c.target.instance)
    seen, stack = {start}, [start]
    while stack:
        node = stack.pop()
        if node == goal:
            return True
        for nxt in succ[node] - seen:
            seen.add(nxt)
            stack.append(nxt)
    return False


def _strongly_connected(nodes: Sequence[str], edges: Sequence[Connection]) -> list[list[str]]:
    """Tarjan's algorithm (iterative); groups in no particular order."""
    succ: dict[str, list[str]] = defaultdict(list)
    for c in edges:
        succ[c.source.instance].append(c.target.instance)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    groups: list[list[str]] = []
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(succ[root]))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, it = work[-1]
            nxt = next(it, None)
            if nxt is not None:
                if nxt not in index:
                    index[nxt] = low[nxt] = len(index)
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(succ[nxt])))
                elif nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                group = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    group.append(member)
                    if member == node:
                        break
                groups.append(group)
    return groups


def _exact_order(nodes: list[str], weight: dict[tuple[str, str], int]) -> list[str]:
    """The order of nodes with the fewest backward weight, lexicographically first."""
    n = len(nodes)
    full = (1 << n) - 1
    # back[v][mask]: weight of the edges from v to the nodes in mask.
    back = [[0] * (1 << n) for _ in range(n)]
    for v in range(n):
        for u in range(n):
            w = weight.get((nodes[v], nodes[u]), 0)
            if w:
                bit = 1 << u
                row = back[v]
                for mask in range(1 << n):
                    if mask & bit:
                        row[mask] += w
    # rest[mask]: least backward weight for ordering the nodes not in mask after mask.
    rest = [0] * (1 << n)
    for mask in range(full - 1, -1, -1):
        rest[mask] = min(back[v][mask] + rest[mask | 1 << v]
                         for v in range(n) if not mask & 1 << v)
    order, mask = [], 0
    while mask != full:
        v = next(v for v in range(n) if not mask & 1 << v
                 and back[v][mask] + rest[mask | 1 << v] == rest[mask])
        order.append(nodes[v])
        mask |= 1 << v
    return order


def _greedy_order(nodes: list[str], weight: dict[tuple[str, str], int]) -> list[str]:
    """Eades-Lin-Smyth: repeatedly place the node with most out- minus in-weight first."""
    left = list(nodes)
    head: list[str] = []
    while left:
        def score(v: str) -> int:
            return (sum(weight.get((v, u), 0) for u in left)
                    - sum(weight.get((u, v), 0) for u in left))
        best = max(left, key=lambda v: (score(v), -nodes.index(v)))
        head.append(best)
        left.remove(best)
    return head


def _topological(nodes: Sequence[str], edges: Sequence[Connection]) -> list[str]:
    rank = {name: i for i, name in enumerate(nodes)}
    indegree = {name: 0 for name in nodes}
    succ: dict[str, list[str]] = defaultdict(list)
    for c in edges:
        succ[c.source.instance].append(c.target.instance)
        indegree[c.target.instance] += 1
    ready = [(rank[n], n) for n in nodes if indegree[n] == 0]
    heapq.heapify(ready)
    order = []
    while ready:
        _, node = heapq.heappop(ready)
        order.append(node)
        for nxt in succ[node]:
            indegree[nxt] -= 1
            if indegree[nxt] == 0:
                heapq.heappush(ready, (rank[nxt], nxt))
    if len(order) != len(nodes):
        raise AssertionError("the uncut connections still form a loop")  # a bug, not user error
    return order


def plan(components: Sequence[str], connections: Sequence[Connection],
         preferred_cuts: Sequence[Connection] = ()) -> Schedule:
    """Order the components and choose the delayed connections (see the module docstring)."""
    rank = {name: i for i, name in enumerate(components)}
    cut: set[Connection] = {c for c in connections if c.source.instance == c.target.instance}
    remaining = [c for c in connections if c not in cut]
    for c in dict.fromkeys(preferred_cuts):
        if c in remaining and _reaches(remaining, c.target.instance, c.source.instance):
            cut.add(c)
            remaining.remove(c)
    for group in _strongly_connected(list(components), remaining):
        if len(group) < 2:
            continue
        members = sorted(group, key=rank.__getitem__)
        inside = [c for c in remaining
                  if c.source.instance in group and c.target.instance in group]
        weight: dict[tuple[str, str], int] = defaultdict(int)
        for c in inside:
            weight[(c.source.instance, c.target.instance)] += 1
        order = (_exact_order if len(members) <= EXACT_LIMIT else _greedy_order)(members, weight)
        pos = {name: i for i, name in enumerate(order)}
        cut.update(c for c in inside if pos[c.source.instance] > pos[c.target.instance])
    gauss_seidel = tuple(c for c in connections if c not in cut)
    delayed = tuple(c for c in connections if c in cut)
    return Schedule(tuple(_topological(components, gauss_seidel)), gauss_seidel, delayed)


def check_coupling(coupling: str) -> None:
    """Raise ValueError unless coupling is one of COUPLINGS."""
    if coupling not in COUPLINGS:
        raise ValueError(f"coupling {coupling!r} is not one of {', '.join(COUPLINGS)}")


def plan_system(system: System, coupling: Coupling = "gauss-seidel") -> Schedule:
    """The schedule the master will use for this System (no FMU is loaded).

    coupling "jacobi": declaration order, every connection delayed."""
    check_coupling(coupling)
    names = [c.name for c in system.components]
    if coupling == "jacobi":
        return Schedule(tuple(names), (), tuple(system.connections))
    return plan(names, system.connections, system.preferred_cuts)
