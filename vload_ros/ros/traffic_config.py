"""
Parameter table and settings of ``traffic_node`` (one table drives declaration and validation).

The traffic comes from a description file (``traffic_file``, docs/traffic.md); ``seed``
overrides its seed. The road is ``road/profile`` (``road_source: topic``, as vehicle_node) or a
road spec (``road_source: spec``: the ``road`` parameter, else the file's ``road``). The
scheduling parameters (``dt``, ``publish_rate``, tick tuning, ``max_lag``), ``tyres`` and the
QoS are vehicle_node's own declarations. Every parameter is read-only: the traffic is fixed at
start-up. :func:`build_settings` validates the whole set into :class:`TrafficSettings`.
"""
from __future__ import annotations

import dataclasses

from .parameters import ParamSpec, ParamTable
from .roughness_config import resolve_csv
from .vehicle_config import NODE_SPECS
from ..core.roadspec import parse_road_spec
from ..core.traffic import lane_tracks, load_traffic, TrafficDescription

ROAD_SOURCES = ('topic', 'spec')
#: vehicle_node's declarations that mean the same in traffic_node.
SHARED = ('dt', 'tick_cpu', 'tick_priority', 'cpu_dma_latency', 'max_steps_per_tick',
          'max_lag', 'tyres', 'qos_depth', 'fast_publish')
_VEHICLE = {spec.name: spec for spec in NODE_SPECS}

SPECS = (
    ParamSpec('traffic_file', 'traffic_example.yaml', 'traffic description (YAML, '
              'docs/traffic.md); a relative path is looked for in the working directory, then '
              'in share/vload_ros/config', '', read_only=True),
    ParamSpec('seed', -1, "seed of every random draw of the traffic (-1: the file's seed)", '-',
              (-1, 2 ** 31 - 1), read_only=True),
    ParamSpec('road_source', 'topic', 'topic: the road of road/profile (roughness_node), as '
              "vehicle_node; spec: the road spec of `road`, else the traffic file's road", '',
              read_only=True, choices=ROAD_SOURCES),
    ParamSpec('road', '', "road spec as vload-sim --road takes it, for road_source spec ('': "
              "the traffic file's road)", '', read_only=True),
    *(_VEHICLE[name] for name in SHARED),
    dataclasses.replace(
        _VEHICLE['publish_rate'], description='tick rate, rounded to a whole number of steps '
        'per tick (real time: at most max_steps_per_tick); contact/loads is published for '
        'every step'),
    dataclasses.replace(
        _VEHICLE['road_frame'], description='frame of contact/loads (and of the per-vehicle '
        'topics)'),
    dataclasses.replace(
        _VEHICLE['qos_reliability'], description='reliability of contact/loads (and of the '
        'per-vehicle topics): reliable (every sample delivered; matches every subscriber) or '
        'best_effort (only best-effort subscribers match; samples may be lost)'),
    ParamSpec('per_vehicle_topics', False, 'also publish vehicles/v<id>/contact/<wheel>/wrench '
              'and point per vehicle, as vehicle_node does (publishers made as a vehicle enters '
              'and destroyed as it leaves; costly for large fleets)', '', read_only=True),
    ParamSpec('worker_process', True, 'lockstep (use_sim_time): compute the steps in a second '
              'process while the node publishes (two cores); real time and per_vehicle_topics '
              'always compute in the node', '', read_only=True),
)

#: The table of traffic_node's parameters.
TABLE = ParamTable(SPECS, 'TrafficNodeConfig')


@dataclasses.dataclass(frozen=True)
class TrafficSettings:
    """The validated traffic: description (seed applied), file, and the road (None: topic)."""

    description: TrafficDescription
    path: str
    road: object | None
    road_spec: str | None


def build_settings(config) -> TrafficSettings:
    """Read and check the traffic of ``config`` (ValueError: one line naming the field)."""
    if not config.traffic_file.strip():
        raise ValueError('traffic_file is empty: give a traffic description (YAML)')
    path = resolve_csv(config.traffic_file.strip(), 'traffic_file')
    desc = load_traffic(path)
    if config.seed >= 0:
        desc = dataclasses.replace(desc, seed=config.seed)
    if config.road_source == 'topic':
        return TrafficSettings(desc, path, None, None)
    spec = config.road.strip() or desc.road
    if not spec:
        raise ValueError(f'road_source spec: no road: set road (a road spec) or `road:` in '
                         f'{path}')
    try:
        road = parse_road_spec(spec)
    except ValueError as exc:
        raise ValueError(f'road {spec!r}: {exc}') from None
    check_road(desc, road)
    return TrafficSettings(desc, path, road, spec)


def check_road(desc: TrafficDescription, road) -> None:
    """Check that every lane of ``desc`` has an entry before its exit on ``road``."""
    lane_tracks(desc, road)
