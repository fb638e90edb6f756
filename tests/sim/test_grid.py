"""Grid plain files written in Python: netgenerate's, to the byte once read."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from golfer.sim import network
from golfer.sim.grid import Grid, write_plain

from .conftest import needs_sumo


def test_a_two_by_one_grid_by_hand() -> None:
    grid = Grid(x_number=2, y_number=1, x_length_m=150.0, y_length_m=100.0, attach_length_m=50.0)
    assert grid.nodes() == {
        "A0": (50.0, 50.0, False),
        "B0": (200.0, 50.0, False),
        "bottom0": (50.0, 0.0, True),
        "top0": (50.0, 100.0, True),
        "bottom1": (200.0, 0.0, True),
        "top1": (200.0, 100.0, True),
        "left0": (0.0, 50.0, True),
        "right0": (250.0, 50.0, True),
    }
    # A0-B0 both ways, and each of the six side roads both ways.
    edges = grid.edges()
    assert len(edges) == len(set(edges)) == 2 + 2 * 6
    assert ("A0", "B0") in edges and ("B0", "A0") in edges
    assert ("left0", "A0") in edges and ("B0", "right0") in edges


def test_args_that_are_no_plain_grid_give_none() -> None:
    assert Grid.from_args(("--spider", "--spider.arm-number=4")) is None
    assert Grid.from_args(("--grid", "--grid.x-number=3")) is None  # no side roads
    assert Grid.from_args(("--grid", "--grid.x-number=3", "--grid.y-number=1", "--rand")) is None
    corridor = Grid.from_args(
        ("--grid", "--grid.x-number=6", "--grid.y-number=1", "--grid.attach-length=90.5")
    )
    assert corridor == Grid(6, 1, 100.0, 100.0, 90.5)
    with pytest.raises(ValueError, match="27 x 1"):
        Grid(27, 1, 100.0, 100.0, 50.0)


def _read(path: Path) -> list[tuple[str, dict[str, str]]]:
    return [(e.tag, dict(e.attrib)) for e in ET.parse(path).getroot()]


@needs_sumo
@pytest.mark.parametrize("layout", ["grid", "corridor"])
def test_the_files_are_netgenerates(tmp_path: Path, layout: str) -> None:
    seed = next(s for s in range(100) if network.draw_spec(s).layout == layout)
    spec = network.draw_spec(seed)
    grid = Grid.from_args(spec.args)
    assert grid is not None
    ours, theirs = tmp_path / "ours", tmp_path / "theirs"
    ours.mkdir()
    theirs.mkdir()
    write_plain(grid, ours / "plain")
    network._run(network.netgenerate_command(spec, theirs / "plain"), theirs)
    for kind in ("nod", "edg"):
        assert _read(ours / f"plain.{kind}.xml") == _read(theirs / f"plain.{kind}.xml")
