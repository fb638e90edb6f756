from golfer.io.protos import map_pb2 as _map_pb2
from golfer.io.protos import scenario_pb2 as _scenario_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class TrackView(_message.Message):
    __slots__ = ("id", "object_type", "states")
    ID_FIELD_NUMBER: _ClassVar[int]
    OBJECT_TYPE_FIELD_NUMBER: _ClassVar[int]
    STATES_FIELD_NUMBER: _ClassVar[int]
    id: int
    object_type: _scenario_pb2.Track.ObjectType
    states: _containers.RepeatedScalarFieldContainer[bytes]
    def __init__(self, id: _Optional[int] = ..., object_type: _Optional[_Union[_scenario_pb2.Track.ObjectType, str]] = ..., states: _Optional[_Iterable[bytes]] = ...) -> None: ...

class LaneView(_message.Message):
    __slots__ = ("speed_limit_mph", "type", "interpolating", "polyline", "entry_lanes", "exit_lanes", "left_boundaries", "right_boundaries", "left_neighbors", "right_neighbors")
    SPEED_LIMIT_MPH_FIELD_NUMBER: _ClassVar[int]
    TYPE_FIELD_NUMBER: _ClassVar[int]
    INTERPOLATING_FIELD_NUMBER: _ClassVar[int]
    POLYLINE_FIELD_NUMBER: _ClassVar[int]
    ENTRY_LANES_FIELD_NUMBER: _ClassVar[int]
    EXIT_LANES_FIELD_NUMBER: _ClassVar[int]
    LEFT_BOUNDARIES_FIELD_NUMBER: _ClassVar[int]
    RIGHT_BOUNDARIES_FIELD_NUMBER: _ClassVar[int]
    LEFT_NEIGHBORS_FIELD_NUMBER: _ClassVar[int]
    RIGHT_NEIGHBORS_FIELD_NUMBER: _ClassVar[int]
    speed_limit_mph: float
    type: _map_pb2.LaneCenter.LaneType
    interpolating: bool
    polyline: _containers.RepeatedScalarFieldContainer[bytes]
    entry_lanes: _containers.RepeatedScalarFieldContainer[int]
    exit_lanes: _containers.RepeatedScalarFieldContainer[int]
    left_boundaries: _containers.RepeatedCompositeFieldContainer[_map_pb2.BoundarySegment]
    right_boundaries: _containers.RepeatedCompositeFieldContainer[_map_pb2.BoundarySegment]
    left_neighbors: _containers.RepeatedCompositeFieldContainer[_map_pb2.LaneNeighbor]
    right_neighbors: _containers.RepeatedCompositeFieldContainer[_map_pb2.LaneNeighbor]
    def __init__(self, speed_limit_mph: _Optional[float] = ..., type: _Optional[_Union[_map_pb2.LaneCenter.LaneType, str]] = ..., interpolating: _Optional[bool] = ..., polyline: _Optional[_Iterable[bytes]] = ..., entry_lanes: _Optional[_Iterable[int]] = ..., exit_lanes: _Optional[_Iterable[int]] = ..., left_boundaries: _Optional[_Iterable[_Union[_map_pb2.BoundarySegment, _Mapping]]] = ..., right_boundaries: _Optional[_Iterable[_Union[_map_pb2.BoundarySegment, _Mapping]]] = ..., left_neighbors: _Optional[_Iterable[_Union[_map_pb2.LaneNeighbor, _Mapping]]] = ..., right_neighbors: _Optional[_Iterable[_Union[_map_pb2.LaneNeighbor, _Mapping]]] = ...) -> None: ...

class RoadLineView(_message.Message):
    __slots__ = ("type", "polyline")
    TYPE_FIELD_NUMBER: _ClassVar[int]
    POLYLINE_FIELD_NUMBER: _ClassVar[int]
    type: _map_pb2.RoadLine.RoadLineType
    polyline: _containers.RepeatedScalarFieldContainer[bytes]
    def __init__(self, type: _Optional[_Union[_map_pb2.RoadLine.RoadLineType, str]] = ..., polyline: _Optional[_Iterable[bytes]] = ...) -> None: ...

class RoadEdgeView(_message.Message):
    __slots__ = ("type", "polyline")
    TYPE_FIELD_NUMBER: _ClassVar[int]
    POLYLINE_FIELD_NUMBER: _ClassVar[int]
    type: _map_pb2.RoadEdge.RoadEdgeType
    polyline: _containers.RepeatedScalarFieldContainer[bytes]
    def __init__(self, type: _Optional[_Union[_map_pb2.RoadEdge.RoadEdgeType, str]] = ..., polyline: _Optional[_Iterable[bytes]] = ...) -> None: ...

class StopSignView(_message.Message):
    __slots__ = ("lane", "position")
    LANE_FIELD_NUMBER: _ClassVar[int]
    POSITION_FIELD_NUMBER: _ClassVar[int]
    lane: _containers.RepeatedScalarFieldContainer[int]
    position: bytes
    def __init__(self, lane: _Optional[_Iterable[int]] = ..., position: _Optional[bytes] = ...) -> None: ...

class PolygonView(_message.Message):
    __slots__ = ("polygon",)
    POLYGON_FIELD_NUMBER: _ClassVar[int]
    polygon: _containers.RepeatedScalarFieldContainer[bytes]
    def __init__(self, polygon: _Optional[_Iterable[bytes]] = ...) -> None: ...

class MapFeatureView(_message.Message):
    __slots__ = ("id", "lane", "road_line", "road_edge", "stop_sign", "crosswalk", "speed_bump", "driveway")
    ID_FIELD_NUMBER: _ClassVar[int]
    LANE_FIELD_NUMBER: _ClassVar[int]
    ROAD_LINE_FIELD_NUMBER: _ClassVar[int]
    ROAD_EDGE_FIELD_NUMBER: _ClassVar[int]
    STOP_SIGN_FIELD_NUMBER: _ClassVar[int]
    CROSSWALK_FIELD_NUMBER: _ClassVar[int]
    SPEED_BUMP_FIELD_NUMBER: _ClassVar[int]
    DRIVEWAY_FIELD_NUMBER: _ClassVar[int]
    id: int
    lane: LaneView
    road_line: RoadLineView
    road_edge: RoadEdgeView
    stop_sign: StopSignView
    crosswalk: PolygonView
    speed_bump: PolygonView
    driveway: PolygonView
    def __init__(self, id: _Optional[int] = ..., lane: _Optional[_Union[LaneView, _Mapping]] = ..., road_line: _Optional[_Union[RoadLineView, _Mapping]] = ..., road_edge: _Optional[_Union[RoadEdgeView, _Mapping]] = ..., stop_sign: _Optional[_Union[StopSignView, _Mapping]] = ..., crosswalk: _Optional[_Union[PolygonView, _Mapping]] = ..., speed_bump: _Optional[_Union[PolygonView, _Mapping]] = ..., driveway: _Optional[_Union[PolygonView, _Mapping]] = ...) -> None: ...

class ScenarioView(_message.Message):
    __slots__ = ("scenario_id", "timestamps_seconds", "current_time_index", "tracks", "dynamic_map_states", "map_features", "sdc_track_index", "objects_of_interest", "tracks_to_predict")
    SCENARIO_ID_FIELD_NUMBER: _ClassVar[int]
    TIMESTAMPS_SECONDS_FIELD_NUMBER: _ClassVar[int]
    CURRENT_TIME_INDEX_FIELD_NUMBER: _ClassVar[int]
    TRACKS_FIELD_NUMBER: _ClassVar[int]
    DYNAMIC_MAP_STATES_FIELD_NUMBER: _ClassVar[int]
    MAP_FEATURES_FIELD_NUMBER: _ClassVar[int]
    SDC_TRACK_INDEX_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_OF_INTEREST_FIELD_NUMBER: _ClassVar[int]
    TRACKS_TO_PREDICT_FIELD_NUMBER: _ClassVar[int]
    scenario_id: str
    timestamps_seconds: _containers.RepeatedScalarFieldContainer[float]
    current_time_index: int
    tracks: _containers.RepeatedCompositeFieldContainer[TrackView]
    dynamic_map_states: _containers.RepeatedCompositeFieldContainer[_scenario_pb2.DynamicMapState]
    map_features: _containers.RepeatedCompositeFieldContainer[MapFeatureView]
    sdc_track_index: int
    objects_of_interest: _containers.RepeatedScalarFieldContainer[int]
    tracks_to_predict: _containers.RepeatedCompositeFieldContainer[_scenario_pb2.RequiredPrediction]
    def __init__(self, scenario_id: _Optional[str] = ..., timestamps_seconds: _Optional[_Iterable[float]] = ..., current_time_index: _Optional[int] = ..., tracks: _Optional[_Iterable[_Union[TrackView, _Mapping]]] = ..., dynamic_map_states: _Optional[_Iterable[_Union[_scenario_pb2.DynamicMapState, _Mapping]]] = ..., map_features: _Optional[_Iterable[_Union[MapFeatureView, _Mapping]]] = ..., sdc_track_index: _Optional[int] = ..., objects_of_interest: _Optional[_Iterable[int]] = ..., tracks_to_predict: _Optional[_Iterable[_Union[_scenario_pb2.RequiredPrediction, _Mapping]]] = ...) -> None: ...
