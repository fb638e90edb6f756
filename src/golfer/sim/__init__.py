"""WOMD-format scenarios simulated with Eclipse SUMO (the ``golfer[sim]`` extra).

Importing this package does not import SUMO; :func:`simulate` reports a missing installation
as :class:`~golfer.errors.MissingDependencyError`.
"""

from golfer.constants import SPLITS
from golfer.sim.runner import SimulationError, SimulationSummary, shard_paths, simulate

__all__ = ["SPLITS", "SimulationError", "SimulationSummary", "shard_paths", "simulate"]
