"""A fluid circuit as a netlist: named nodes (junctions, chambers, accumulators) joined by
branches (damper valves, pipes), in the spirit of Modelica connectors.

Topology is data: the half-car's two roll-resistant circuits, a bounce or warp
interconnection, or a full car are different netlists, built in Python or read from a table
(TOML), and assembled by :class:`~his_exudyn.hydraulics.network.FluidNetwork`.
"""

from __future__ import annotations

from collections import deque
from typing import Any, Iterable, Mapping

from ..errors import ParameterError
from .elements import BRANCH_TYPES, NODE_TYPES, Accumulator, Chamber, DamperValve, Junction, Pipe

Node = Junction | Chamber | Accumulator
Branch = DamperValve | Pipe


class Circuit:
    """A closed fluid circuit: nodes and the branches joining them.

    >>> c = Circuit("A")
    >>> c.add(Chamber("cyl", strut="left", side="upper", area=5e-4, dead_length=0.1))
    >>> c.add(Junction("j"))
    >>> c.add(DamperValve("v", "cyl", "j", resistance=5e9))
    """

    def __init__(self, name: str, elements: Iterable[Node | Branch] = ()):
        if not name or not isinstance(name, str):
            raise ParameterError(f"circuit name {name!r} must be a non-empty string")
        self.name = name
        self.nodes: dict[str, Node] = {}
        self.branches: list[Branch] = []
        for e in elements:
            self.add(e)

    def add(self, element: Node | Branch) -> Node | Branch:
        names = set(self.nodes) | {b.name for b in self.branches}
        if element.name in names:
            raise ParameterError(f"circuit {self.name}: element name '{element.name}' is used twice")
        if isinstance(element, (Junction, Chamber, Accumulator)):
            self.nodes[element.name] = element
        elif isinstance(element, (DamperValve, Pipe)):
            self.branches.append(element)
        else:
            raise ParameterError(f"circuit {self.name}: {element!r} is not a circuit element")
        return element

    @property
    def chambers(self) -> list[Chamber]:
        return [n for n in self.nodes.values() if isinstance(n, Chamber)]

    @property
    def accumulators(self) -> list[Accumulator]:
        return [n for n in self.nodes.values() if isinstance(n, Accumulator)]

    def check(self) -> None:
        """Every branch joins two known, different nodes and the circuit is connected."""
        if not self.nodes:
            raise ParameterError(f"circuit {self.name}: has no nodes")
        adjacency: dict[str, set[str]] = {n: set() for n in self.nodes}
        for b in self.branches:
            for end in (b.a, b.b):
                if end not in self.nodes:
                    raise ParameterError(
                        f"circuit {self.name}: {type(b).__name__.lower()} {b.name} joins unknown node '{end}'")
            if b.a == b.b:
                raise ParameterError(f"circuit {self.name}: branch {b.name} joins node '{b.a}' to itself")
            adjacency[b.a].add(b.b)
            adjacency[b.b].add(b.a)
        start = next(iter(self.nodes))
        seen, todo = {start}, deque([start])
        while todo:
            for nxt in adjacency[todo.popleft()] - seen:
                seen.add(nxt)
                todo.append(nxt)
        lonely = [n for n in self.nodes if n not in seen]
        if lonely:
            raise ParameterError(f"circuit {self.name}: node(s) {', '.join(lonely)} not connected to '{start}'")

    # ------------------------------------------------------------ tables (TOML)
    @classmethod
    def from_dict(cls, name: str, table: Mapping[str, Any]) -> "Circuit":
        """Build from ``{"nodes": [{"type": "chamber", "name": ..., ...}], "branches": [...]}``.

        Node types: junction, chamber, accumulator; branch types: valve, pipe; the other keys
        are the element's fields (SI units).
        """
        circuit = cls(name)
        for group, types in (("nodes", NODE_TYPES), ("branches", BRANCH_TYPES)):
            for i, entry in enumerate(table.get(group, [])):
                entry = dict(entry)
                kind = entry.pop("type", None)
                where = f"circuit {name}: {group}[{i}]"
                if kind not in types:
                    raise ParameterError(f"{where}: type = {kind!r} must be one of {', '.join(types)}")
                try:
                    element = types[kind](**entry)
                except TypeError as exc:
                    raise ParameterError(f"{where} ({kind}): {exc}") from None
                circuit.add(element)
        unknown = set(table) - {"nodes", "branches"}
        if unknown:
            raise ParameterError(f"circuit {name}: unknown key(s) {', '.join(sorted(unknown))}")
        circuit.check()
        return circuit

    def __repr__(self):
        return f"Circuit({self.name!r}, nodes={list(self.nodes)}, branches={[b.name for b in self.branches]})"
