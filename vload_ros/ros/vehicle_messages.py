"""Map the vehicle core's step outputs to preallocated ROS messages.

Sign and frame conventions (REP 103, z up):

* ``contact/<wheel>/wrench`` (frame ``road``): the force the tyre applies to the road, so
  ``force.z = -F`` with F >= 0 the compressive contact load; no torque about the contact centre.
* ``contact/<wheel>/point`` (frame ``road``): x = chainage, y = track, z = road elevation.
* ``odom``: road -> base_link at the centre of gravity; position.z = body heave x_s (m, from static
  equilibrium); orientation = rotation about +y by ``-theta`` (the paper's theta > 0 lifts the
  front; a positive REP 103 pitch about +y with x forward lowers it).
* ``body/accel`` (frame base_link): linear.z = x_s'', angular.y = -theta''.
* ``body/joint_states``: the DOF names with the paper's signs (theta > 0 front up), position and
  velocity.

Messages are serialized once (``serialized.MessageTemplate``) and only their numeric fields are
rewritten in the CDR bytes each tick.
"""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import AccelStamped, PointStamped, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState, PointCloud2, PointField

from .conversions import ros_pitch_from_theta as ros_pitch
from .serialized import MessageTemplate


def _setter(path: str):
    """Setter ``f(msg, value)`` of the dotted attribute ``path`` (``'wrench.force.z'``)."""
    *parents, leaf = path.split('.')

    def set_value(msg, value):
        for name in parents:
            msg = getattr(msg, name)
        setattr(msg, leaf, value)
    return set_value


def _item_setter(field: str, index: int):
    def set_item(msg, value):
        getattr(msg, field)[index] = value
    return set_item


class VehicleMessages:
    """Preserialized messages of one vehicle; ``fill_*`` write one step's outputs into them.

    After ``fill_loads``, ``wrenches[j]`` and ``points[j]`` are the CDR bytes of wheel j's
    WrenchStamped and PointStamped; after ``fill_body``, ``joint_state``, ``accel`` and ``odom``
    the body messages (publish them as they are: ``Publisher.publish`` takes bytes).
    """

    def __init__(self, model, road_frame: str, base_frame: str, track_y: float) -> None:
        self.model = model
        self.track_y = float(track_y)
        n = model.n_dof
        self._wrench = []
        self._point = []
        for _ in model.wheel_names:
            w = WrenchStamped()
            w.header.frame_id = road_frame
            self._wrench.append(MessageTemplate(w, [_setter('wrench.force.z')]))
            p = PointStamped()
            p.header.frame_id = road_frame
            p.point.y = self.track_y
            self._point.append(MessageTemplate(p, [_setter('point.x'), _setter('point.z')]))
        js = JointState()
        js.header.frame_id = base_frame
        js.name = list(model.dof_names)
        js.position = [0.0] * n
        js.velocity = [0.0] * n
        self._joint = MessageTemplate(
            js, [_item_setter('position', i) for i in range(n)]
            + [_item_setter('velocity', i) for i in range(n)])
        acc = AccelStamped()
        acc.header.frame_id = base_frame
        self._accel = MessageTemplate(acc, [_setter('accel.linear.z'), _setter('accel.angular.y')])
        od = Odometry()
        od.header.frame_id = road_frame
        od.child_frame_id = base_frame
        od.pose.pose.position.y = self.track_y
        self._odom = MessageTemplate(od, [
            _setter('pose.pose.position.x'), _setter('pose.pose.position.z'),
            _setter('pose.pose.orientation.y'), _setter('pose.pose.orientation.w'),
            _setter('twist.twist.linear.x'), _setter('twist.twist.linear.z'),
            _setter('twist.twist.angular.y')])
        names = model.dof_names
        self._i_heave = names.index('x_s') if 'x_s' in names else None
        self._i_theta = names.index('theta') if 'theta' in names else None
        self.wrenches: list[bytes] = [t.bytes() for t in self._wrench]
        self.points: list[bytes] = [t.bytes() for t in self._point]
        self.joint_state = self._joint.bytes()
        self.accel = self._accel.bytes()
        self.odom = self._odom.bytes()

    def fill_loads(self, out, sec: int, nanosec: int) -> None:
        """Contact wrench (force.z = -F) and contact point of every wheel at stamp sec.nanosec."""
        force, wheel_x, wheel_y = out.force, out.wheel_x, out.wheel_y
        for j in range(len(self._wrench)):
            w = self._wrench[j]
            w.set_stamp(sec, nanosec)
            w.set(0, -float(force[j]))
            self.wrenches[j] = w.bytes()
            p = self._point[j]
            p.set_stamp(sec, nanosec)
            p.set(0, float(wheel_x[j]))
            p.set(1, float(wheel_y[j]))
            self.points[j] = p.bytes()

    def fill_body(self, out, sec: int, nanosec: int) -> None:
        """Joint states (paper signs), body acceleration and odometry (REP 103 pitch)."""
        js = self._joint
        js.set_stamp(sec, nanosec)
        n = len(out.x)
        for i in range(n):
            js.set(i, float(out.x[i]))
            js.set(n + i, float(out.xdot[i]))
        self.joint_state = js.bytes()
        heave = heave_v = heave_a = theta = theta_v = theta_a = 0.0
        if self._i_heave is not None:
            i = self._i_heave
            heave, heave_v, heave_a = float(out.x[i]), float(out.xdot[i]), float(out.xddot[i])
        if self._i_theta is not None:
            i = self._i_theta
            theta, theta_v, theta_a = float(out.x[i]), float(out.xdot[i]), float(out.xddot[i])
        acc = self._accel
        acc.set_stamp(sec, nanosec)
        acc.set(0, heave_a)
        acc.set(1, ros_pitch(theta_a))
        self.accel = acc.bytes()
        od = self._odom
        od.set_stamp(sec, nanosec)
        half = 0.5 * ros_pitch(theta)
        for i, value in enumerate((float(out.cg_x), heave, math.sin(half), math.cos(half),
                                   float(out.speed), heave_v, ros_pitch(theta_v))):
            od.set(i, value)
        self.odom = od.bytes()


class FootprintCloud:
    """PointCloud2 of every tyre's distributed load at its current force.

    Fields (FLOAT64): ``x`` (chainage, m), ``y`` (lateral, m), ``load`` (N/m for the 1-D footprint,
    Pa for the 2-D one). Sample offsets are fixed at construction; each fill rewrites the values.
    """

    def __init__(self, footprint, n_wheels: int, points_along: int, points_across: int,
                 frame_id: str, track_y: float) -> None:
        self.footprint = footprint
        self.two_d = hasattr(footprint, 'width')
        half_x = footprint.length / 2 if footprint.truncate else footprint.length
        dx = np.linspace(-half_x, half_x, points_along)
        if self.two_d:
            half_y = footprint.width / 2 if footprint.truncate else footprint.width
            dy = np.linspace(-half_y, half_y, points_across)
            gx, gy = np.meshgrid(dx, dy, indexing='ij')
            self._dx, self._dy = gx.ravel(), gy.ravel()
            self._shape = footprint.pressure(self._dx, self._dy, 1.0)
        else:
            self._dx, self._dy = dx, np.zeros_like(dx)
            self._shape = footprint.load(self._dx, 1.0)
        self.n_wheels = n_wheels
        self.track_y = float(track_y)
        per = self._dx.size
        self._data = np.zeros((n_wheels * per, 3))
        msg = PointCloud2()
        msg.header.frame_id = frame_id
        msg.height = 1
        msg.width = n_wheels * per
        msg.fields = [PointField(name=n, offset=8 * i, datatype=PointField.FLOAT64, count=1)
                      for i, n in enumerate(('x', 'y', 'load'))]
        msg.is_bigendian = False
        msg.point_step = 24
        msg.row_step = 24 * msg.width
        msg.is_dense = True
        self._data[:, 1] = self.track_y + np.tile(self._dy, n_wheels)
        self._template = MessageTemplate(
            msg, block=(lambda m, data: setattr(m, 'data', data), self._data.nbytes))

    def fill(self, out, sec: int, nanosec: int) -> bytes:
        """CDR bytes of the footprints at ``out.wheel_x`` and ``out.force`` (linear in F)."""
        per = self._dx.size
        d = self._data
        for j in range(self.n_wheels):
            rows = slice(j * per, (j + 1) * per)
            np.add(self._dx, out.wheel_x[j], out=d[rows, 0])
            np.multiply(self._shape, out.force[j], out=d[rows, 2])
        t = self._template
        t.set_stamp(sec, nanosec)
        t.set_block(d.astype('<f8', copy=False).data.cast('B'))
        return t.bytes()
