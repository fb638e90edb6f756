"""Grid networks' plain XML files written in Python, as SUMO's ``netgenerate --grid`` writes them.

Most networks are grids (every corridor is one a junction deep), and starting ``netgenerate``
costs more than the grid takes to write: its binary loads over a hundred shared libraries.
:func:`write_plain` writes the same node and edge files (``tests/sim/test_grid.py`` compares them
with netgenerate's), so the networks built from them are the same to the byte.

Legend: a grid has ``x_number`` columns (``A``, ``B``, ...) and ``y_number`` rows (``0``, ``1``,
...) of junctions; every side has a road out to a dead end ``attach_length_m`` beyond it
(netgenerate's ``left<row>``, ``right<row>``, ``bottom<column>``, ``top<column>``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from string import ascii_uppercase

DEFAULT_LENGTH_M = 100.0
"""netgenerate's ``--grid.x-length`` and ``--grid.y-length`` when not given."""
DEFAULT_SPEED = "13.89"
"""netgenerate's default edge speed, as it writes it (the simulator draws its own)."""
_HEAD = (
    'version="1.20" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" '
    'xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/{kind}_file.xsd"'
)


@dataclass(frozen=True)
class Grid:
    """A grid's size: junctions per row and column, block lengths and side roads, metres."""

    x_number: int
    y_number: int
    x_length_m: float
    y_length_m: float
    attach_length_m: float

    def __post_init__(self) -> None:
        if not 1 <= self.x_number <= len(ascii_uppercase) or self.y_number < 1:
            raise ValueError(f"a grid of {self.x_number} x {self.y_number} junctions")
        if min(self.x_length_m, self.y_length_m, self.attach_length_m) <= 0.0:
            raise ValueError("grid lengths must be positive")

    @classmethod
    def from_args(cls, args: tuple[str, ...]) -> Grid | None:
        """The grid of netgenerate arguments ``args`` (``--grid`` and ``--grid.<name>=value``
        only, with side roads), or None for any other network."""
        if not args or args[0] != "--grid":
            return None
        values = {"x-length": DEFAULT_LENGTH_M, "y-length": DEFAULT_LENGTH_M}
        for arg in args[1:]:
            name, _, value = arg.removeprefix("--grid.").partition("=")
            if not arg.startswith("--grid.") or not value:
                return None
            values[name] = float(value)
        if values.keys() != {"x-number", "y-number", "x-length", "y-length", "attach-length"}:
            return None
        return cls(
            x_number=int(values["x-number"]),
            y_number=int(values["y-number"]),
            x_length_m=values["x-length"],
            y_length_m=values["y-length"],
            attach_length_m=values["attach-length"],
        )

    def nodes(self) -> dict[str, tuple[float, float, bool]]:
        """Node id -> (x, y, is a dead end), the first junction ``attach_length_m`` from the
        origin on both axes."""
        a = self.attach_length_m
        xs = [a + i * self.x_length_m for i in range(self.x_number)]
        ys = [a + j * self.y_length_m for j in range(self.y_number)]
        width, height = xs[-1] + a, ys[-1] + a
        out = {
            f"{ascii_uppercase[i]}{j}": (x, y, False)
            for i, x in enumerate(xs)
            for j, y in enumerate(ys)
        }
        for i, x in enumerate(xs):
            out[f"bottom{i}"] = (x, 0.0, True)
            out[f"top{i}"] = (x, height, True)
        for j, y in enumerate(ys):
            out[f"left{j}"] = (0.0, y, True)
            out[f"right{j}"] = (width, y, True)
        return out

    def edges(self) -> list[tuple[str, str]]:
        """(from, to) of every edge: each junction to its four neighbours (a junction, or the
        dead end of the side road beyond the grid's edge) and each dead end back."""
        out = []
        for i in range(self.x_number):
            for j in range(self.y_number):
                here = f"{ascii_uppercase[i]}{j}"
                for di, beyond in ((1, f"right{j}"), (-1, f"left{j}")):
                    inside = 0 <= i + di < self.x_number
                    out.append((here, f"{ascii_uppercase[i + di]}{j}" if inside else beyond))
                for dj, beyond in ((1, f"top{i}"), (-1, f"bottom{i}")):
                    inside = 0 <= j + dj < self.y_number
                    out.append((here, f"{ascii_uppercase[i]}{j + dj}" if inside else beyond))
        out += [(b, a) for a, b in out if not b[0].isupper()]
        return out


def _f(value: float) -> str:
    return f"{value:.2f}"


def write_plain(grid: Grid, prefix: Path) -> None:
    """Write ``<prefix>.nod.xml`` and ``<prefix>.edg.xml`` of ``grid`` (one lane per edge, as
    ``netgenerate --default.lanenumber=1`` does), nodes and edges sorted by id."""
    nodes = grid.nodes()
    width = max(x for x, _, _ in nodes.values())
    height = max(y for _, y, _ in nodes.values())
    bounds = f"0.00,0.00,{_f(width)},{_f(height)}"
    node_rows = [
        f'    <node id="{n}" x="{_f(x)}" y="{_f(y)}" '
        + ('type="dead_end" fringe="outer"/>' if end else 'type="priority"/>')
        for n, (x, y, end) in sorted(nodes.items())
    ]
    location = (
        f'    <location netOffset="0.00,0.00" convBoundary="{bounds}" origBoundary="{bounds}" '
        'projParameter="!"/>'
    )
    Path(f"{prefix}.nod.xml").write_text(
        "\n".join(
            [f"<nodes {_HEAD.format(kind='nodes')}>", location, "", *node_rows, "</nodes>", ""]
        )
    )
    edge_rows = [
        f'    <edge id="{a}{b}" from="{a}" to="{b}" priority="-1" numLanes="1" '
        f'speed="{DEFAULT_SPEED}"/>'
        for a, b in sorted(grid.edges(), key=lambda e: e[0] + e[1])
    ]
    Path(f"{prefix}.edg.xml").write_text(
        "\n".join([f"<edges {_HEAD.format(kind='edges')}>", *edge_rows, "</edges>", ""])
    )
