"""Agent-centric features, the preprocessed cache, and data loading for the Golfer model."""

from golfer.data.batch import Batch
from golfer.data.cache import CacheMeta
from golfer.data.collate import collate
from golfer.data.config import FeatureConfig
from golfer.data.dataset import CacheDataset
from golfer.data.features import RoadPolylines, build_samples, road_polylines, select_targets
from golfer.data.online import iter_scenario_batches, iter_scenario_samples
from golfer.data.preprocess import PreprocessSummary, preprocess
from golfer.data.sample import Sample, SampleSet
from golfer.data.tokens import NO_SIGNAL, agent_context, road_context

__all__ = [
    "NO_SIGNAL",
    "Batch",
    "CacheDataset",
    "CacheMeta",
    "FeatureConfig",
    "PreprocessSummary",
    "RoadPolylines",
    "Sample",
    "SampleSet",
    "agent_context",
    "build_samples",
    "collate",
    "iter_scenario_batches",
    "iter_scenario_samples",
    "preprocess",
    "road_context",
    "road_polylines",
    "select_targets",
]
