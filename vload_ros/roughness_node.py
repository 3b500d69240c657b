"""roughness_node: parameters -> road core profile -> ``road/profile`` + ``road/info``.

The node declares its parameters (:data:`PARAMS`, one table for descriptors, validation and the
frozen :data:`RoughnessConfig`), builds the road with the road core (vload_ros.core.road, iri) and
publishes it latched: reliable + transient_local, history deep enough for every chunk of the
largest allowed road, so a subscriber started later still gets the whole road.  Every road has
a new, strictly increasing ``header.stamp`` shared by its chunks; a ``road/info`` DiagnosticStatus
after the chunks announces chunk count, points and a summary (see vload_ros.ros.conversions).

A non-empty ``spec`` parameter replaces ``type`` and the per-type parameters by a road
specification in vload-sim's grammar (vload_ros.core.roadspec: superpositions, ramps, ...): the
same string gives the same road as ``vload-sim --road``, sampled on the node's x0/length/dx grid.

A parameter change (``ros2 param set``, or set_parameters from code) rebuilds and republishes the
road; an invalid change is rejected with the reason (parameter and unit) and the old road stays.
No physics here: the road, its rms and IRI come from the core.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from vload_ros.core import iri as core_iri
from vload_ros.core import road as core_road
from vload_ros.core.roadspec import parse_road_spec
from vload_ros.ros.conversions import (profile_to_pointcloud2, road_info_msg, stamp_to_msg,
                                       stamp_to_ns)
from vload_ros.ros.node_main import run_node
from vload_ros.ros.parameters import ParameterBinding, ParamSpec, ParamTable

__all__ = ['RoughnessNode', 'PARAMS', 'RoughnessConfig', 'RoadBuild', 'build_road',
           'build_from_values', 'ROAD_TYPES', 'PROFILE_TOPIC', 'INFO_TOPIC', 'main']

#: Road types of the ``type`` parameter.
ROAD_TYPES = ('iso8608', 'harmonic', 'bump', 'step', 'flat', 'csv')
#: Relative topic names (the node's namespace applies).
PROFILE_TOPIC = 'road/profile'
INFO_TOPIC = 'road/info'

PARAMS = ParamTable((
    ParamSpec('type', 'iso8608', 'road type', '', choices=ROAD_TYPES),
    ParamSpec('spec', '', "road specification as vload-sim --road takes it (e.g. "
              "'iso8608:class=C,seed=1 + bump:height=0.05,length=0.5,at=100'), sampled on the "
              "x0/length/dx grid; non-empty: replaces type and the per-type parameters", ''),
    # ISO 8608 random road
    ParamSpec('road_class', 'C', 'ISO 8608 class (A best .. H worst)', '',
              choices=tuple('ABCDEFGH')),
    ParamSpec('waviness', 2.0, 'ISO 8608 waviness w of Gd(n) = Gd(n0) (n/n0)^-w', '-',
              (0.5, 4.0)),
    ParamSpec('n_min', core_road.ISO8608_N_MIN, 'ISO 8608 band: lowest spatial frequency',
              'cycles/m', (1e-4, 10.0)),
    ParamSpec('n_max', core_road.ISO8608_N_MAX, 'ISO 8608 band: highest spatial frequency '
              '(<= 1 / (2 dx))', 'cycles/m', (1e-3, 500.0)),
    ParamSpec('seed', 0, 'random seed of the ISO 8608 phases (same seed, same road)', '-',
              (0, 2**31 - 1)),
    # grid (iso8608, spec and the sampled analytic roads; csv keeps its own grid)
    ParamSpec('length', 1000.0, 'road length', 'm', (0.01, 1.0e5)),
    ParamSpec('dx', 0.05, 'sample spacing of the published profile', 'm', (1e-3, 10.0)),
    ParamSpec('x0', 0.0, 'chainage of the first sample', 'm', (-1.0e7, 1.0e7)),
    # harmonic: z = amplitude cos(2 pi (x / wavelength) + phase)
    ParamSpec('amplitude', 0.01, 'harmonic amplitude', 'm', (0.0, 1.0)),
    ParamSpec('wavelength', 5.0, 'harmonic wavelength', 'm', (0.01, 1.0e4)),
    ParamSpec('phase', 0.0, 'harmonic phase', 'rad', (-2.0 * math.pi, 2.0 * math.pi)),
    # bump (cosine, pothole if height < 0) and step
    ParamSpec('height', 0.05, 'bump or step height (< 0: pothole / step down)', 'm',
              (-1.0, 1.0)),
    ParamSpec('bump_length', 0.5, 'bump base length', 'm', (0.01, 1.0e3)),
    ParamSpec('at', 10.0, 'chainage where the bump or step starts', 'm', (-1.0e7, 1.0e7)),
    # measured profile
    ParamSpec('file', '', 'csv profile (chainage m, elevation m) for type csv; relative paths '
              'are searched in the working directory, then share/vload_ros/config', ''),
    # output
    ParamSpec('frame_id', 'road', 'header.frame_id of the profile', '', read_only=True),
    ParamSpec('track_y', 0.0, 'lateral position y of the profile track', 'm', (-100.0, 100.0)),
    ParamSpec('max_points', 1_000_000, 'most points of one road (sets the QoS history depth)',
              '-', (2, 10_000_000), read_only=True),
    ParamSpec('max_points_per_msg', 20_000, 'points per PointCloud2 chunk', '-', (2, 1_000_000),
              read_only=True),
), config_name='RoughnessConfig')

#: Frozen config dataclass generated from :data:`PARAMS`.
RoughnessConfig = PARAMS.config_class


@dataclass(frozen=True)
class RoadBuild:
    """A built road ready to publish: the sampled profile and its summary figures."""

    config: object  # RoughnessConfig
    profile: core_road.RoadProfile
    rms: float  # m, rms of z about its mean
    iri: float  # m/km, NaN if not computable

    def summary(self) -> str:
        """Return the one-line log text: type, class, length, rms and IRI."""
        c = self.config
        if _uses_spec(c):
            kind = f'spec {spec_text(c)!r}'
        elif c.type == 'iso8608':
            kind = f'iso8608 class {c.road_class}'
        else:
            kind = c.type
        iri = f'{self.iri:.2f} m/km' if math.isfinite(self.iri) else 'n/a'
        return (f'road {kind}: length {self.profile.length:g} m ({self.profile.n} points, dx '
                f'{self.profile.dx:g} m), rms {1000.0 * self.rms:.2f} mm, IRI {iri}')


def spec_text(config) -> str:
    """``config.spec`` on one line: each run of whitespace (a YAML block's newlines) as one space.

    Log lines, rejection reasons and ``road/info`` then stay one line each; the grammar treats
    any whitespace as a separator, so the road is the same.
    """
    return ' '.join(config.spec.split())


def _uses_spec(config) -> bool:
    """True if the road comes from the ``spec`` parameter (blank means: not used)."""
    return bool(spec_text(config))


def _resolve_csv(path: str, what: str = 'file') -> str:
    """Return the csv file ``path`` names: as given (working directory), else in share/config."""
    if not path:
        raise ValueError("file is empty: type csv needs a profile (chainage m, elevation m)")
    candidates = [os.path.expanduser(path)]
    if not os.path.isabs(path):
        try:
            from ament_index_python.packages import get_package_share_directory
            candidates.append(os.path.join(get_package_share_directory('vload_ros'), 'config',
                                           path))
        except (ImportError, LookupError, OSError, ValueError):
            pass  # not installed: the working directory is the only place to look
    for c in candidates:
        if os.path.isfile(c):
            return c
    raise ValueError(f'{what} {path!r} not found (looked in {", ".join(candidates)})')


def _resolve_spec_csv(path: str) -> str:
    return _resolve_csv(path, 'csv path')


def _sample_spec(config, n: int) -> core_road.RoadProfile:
    """Sample the road of ``config.spec`` at x0 + k dx, k = 0 .. n - 1 (m).

    The spec is parsed exactly as vload-sim does (same default length and dx of gridded terms),
    so the samples are vload-sim's road at these chainages; the node's grid only samples it.
    Every point must lie where the road is defined: outside a gridded term the core would hold
    its end value, a made-up road.
    """
    c = config
    if n < 2:
        raise ValueError(f'length ({c.length:g} m) must be at least dx ({c.dx:g} m)')
    # No vehicle speed here (speed=None refuses harmonic:omega=); a gridded term is bounded by
    # max_points like the published road, counted before an iso8608 term is generated.
    road = parse_road_spec(spec_text(c), speed=None, resolve_path=_resolve_spec_csv,
                           max_samples=c.max_points)
    x_last = c.x0 + (n - 1) * c.dx
    # A rounding-level overshoot of a term's end (e.g. 1000 m as 20000 x 0.05 m) is not off road.
    tol = 1e-6 * c.dx
    if c.x0 < road.x_start - tol or x_last > road.x_end + tol:
        raise ValueError(f'the spec road is defined on {road.x_start:g} .. {road.x_end:g} m, the '
                         f'published grid x0 .. x0 + length is {c.x0:g} .. {x_last:g} m: change '
                         f'x0 (m) or length (m), or the gridded term (its x0, length keys)')
    return core_road.sample(road, c.x0, c.dx, n)


def build_road(config) -> RoadBuild:
    """Build the road of ``config`` with the road core; ValueError (with units) if invalid."""
    c = config
    # Samples the generators will make (iso8608 rounds the length up to whole dx, the sampled
    # analytic roads down): checked first so that a huge request fails before allocating it.
    n = int(math.floor(c.length / c.dx + 1e-9)) + 1
    spec = _uses_spec(c)
    n_gen = math.ceil(c.length / c.dx - 1e-9) + 1 if c.type == 'iso8608' and not spec else n
    if (spec or c.type != 'csv') and n_gen > c.max_points:
        raise ValueError(f'length {c.length:g} m / dx {c.dx:g} m makes {n_gen} points, more than '
                         f'max_points ({c.max_points}): raise dx (m) or shorten length (m)')
    if spec:
        profile = _sample_spec(c, n)
    elif c.type == 'iso8608':
        profile = core_road.iso8608(c.road_class, length=c.length, dx=c.dx, seed=c.seed,
                                    waviness=c.waviness, n_min=c.n_min, n_max=c.n_max, x0=c.x0)
    elif c.type == 'csv':
        profile = core_road.from_csv(_resolve_csv(c.file))
    else:
        if n < 2:
            raise ValueError(f'length ({c.length:g} m) must be at least dx ({c.dx:g} m)')
        if c.type == 'harmonic':
            road = core_road.harmonic(c.amplitude, c.wavelength, c.phase)
        elif c.type == 'bump':
            road = core_road.bump(c.height, c.bump_length, c.at)
        elif c.type == 'step':
            road = core_road.step(c.height, c.at)
        elif c.type == 'flat':
            road = core_road.flat()
        else:  # the choices check of PARAMS makes this unreachable
            raise ValueError(f'type {c.type!r} is not one of {", ".join(ROAD_TYPES)}')
        profile = core_road.sample(road, c.x0, c.dx, n)
    if profile.n > c.max_points:
        raise ValueError(f'the road has {profile.n} points, more than max_points '
                         f'({c.max_points}): raise dx (m) or shorten length (m)')
    z = profile.z
    rms = float(np.sqrt(np.mean((z - z.mean()) ** 2)))
    try:
        iri = float(core_iri.iri(profile))
    except ValueError:
        iri = math.nan  # e.g. a road shorter than the IRI smoothing base
    return RoadBuild(config=c, profile=profile, rms=rms, iri=iri)


def build_from_values(values: dict) -> RoadBuild:
    """Build the road from a ``{parameter: value}`` dict (the parameter binding's ``build``)."""
    return build_road(PARAMS.config(values))


def latched_qos(depth: int) -> QoSProfile:
    """Return reliable + transient_local QoS keeping ``depth`` messages for late subscribers."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(1, int(depth)),
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


class RoughnessNode(Node):
    """Publish the road profile built from the node's parameters (see the module docstring).

    :param node_name: node name (default ``roughness_node``)
    :param kwargs: passed to ``rclpy.node.Node`` (``context``, ``parameter_overrides``,
        ``namespace``, ``cli_args``, ...)
    :raises ValueError: the initial parameters do not make a valid road
    """

    def __init__(self, node_name: str = 'roughness_node', **kwargs):
        """Declare the parameters, build the first road, create the publishers, publish."""
        super().__init__(node_name, **kwargs)
        self._binding = ParameterBinding(self, PARAMS, build_from_values)
        cfg = self._binding.config
        depth = math.ceil(cfg.max_points / cfg.max_points_per_msg)
        self.profile_pub = self.create_publisher(PointCloud2, PROFILE_TOPIC, latched_qos(depth))
        # Only the newest info matters: a late joiner must assemble the current road.
        self.info_pub = self.create_publisher(DiagnosticStatus, INFO_TOPIC, latched_qos(1))
        self._last_stamp_ns = -1
        self.road: RoadBuild | None = None
        self.stamp_ns: int = -1
        self.published_roads = 0
        self._binding.activate(self._publish)

    @property
    def config(self):
        """Frozen config of the current road."""
        return self._binding.config

    def _next_stamp(self):
        # A newer stamp marks a new road, even if the clock did not move (sim time at 0, or two
        # changes within one clock tick).
        now = stamp_to_ns(self.get_clock().now().to_msg())
        ns = max(now, self._last_stamp_ns + 1)
        self._last_stamp_ns = ns
        return stamp_to_msg(ns)

    def _publish(self, built: RoadBuild) -> None:
        c = built.config
        p = built.profile
        stamp = self._next_stamp()
        chunks = profile_to_pointcloud2(p.x, c.track_y, p.z, c.frame_id, stamp,
                                        c.max_points_per_msg)
        for msg in chunks:
            self.profile_pub.publish(msg)
        summary = built.summary()
        spec = _uses_spec(c)
        extra = {'type': 'spec' if spec else c.type, 'length_m': p.length, 'dx_m': p.dx,
                 'rms_m': built.rms, 'iri_m_per_km': built.iri, 'track_y_m': c.track_y}
        if spec:
            # A recorded bag then says what the road was: the string reproduces it.
            extra['spec'] = spec_text(c)
        elif c.type == 'iso8608':
            extra.update(road_class=c.road_class, seed=c.seed, waviness=c.waviness,
                         n_min_cycles_per_m=c.n_min, n_max_cycles_per_m=c.n_max)
        elif c.type == 'csv':
            extra['file'] = c.file
        self.info_pub.publish(road_info_msg(
            stamp, c.frame_id, len(chunks), p.n, float(p.x0), float(p.x_end),
            name=self.get_fully_qualified_name(), message=summary, extra=extra))
        self.road = built
        self.stamp_ns = stamp_to_ns(stamp)
        self.published_roads += 1
        self.get_logger().info(f'{summary}, {len(chunks)} chunk(s), stamp {stamp.sec}.'
                               f'{stamp.nanosec:09d}')


def main(args=None) -> int:
    """Entry point of ``ros2 run vload_ros roughness_node``; returns the exit code."""
    return run_node(RoughnessNode, 'roughness_node', args)


if __name__ == '__main__':
    raise SystemExit(main())
