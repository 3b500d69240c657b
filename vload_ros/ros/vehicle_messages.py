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

Messages are built once and only their numeric fields are rewritten each tick.
"""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import AccelStamped, PointStamped, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState, PointCloud2, PointField

from .conversions import ros_pitch_from_theta as ros_pitch


class VehicleMessages:
    """Preallocated messages of one vehicle; ``fill`` writes one step's outputs into them."""

    def __init__(self, model, road_frame: str, base_frame: str, track_y: float) -> None:
        self.model = model
        self.track_y = float(track_y)
        self.wrenches = [WrenchStamped() for _ in model.wheel_names]
        self.points = [PointStamped() for _ in model.wheel_names]
        for msg in (*self.wrenches, *self.points):
            msg.header.frame_id = road_frame
        self.joint_state = JointState()
        self.joint_state.header.frame_id = base_frame
        self.joint_state.name = list(model.dof_names)
        self.accel = AccelStamped()
        self.accel.header.frame_id = base_frame
        self.odom = Odometry()
        self.odom.header.frame_id = road_frame
        self.odom.child_frame_id = base_frame
        self.odom.pose.pose.orientation.w = 1.0
        names = model.dof_names
        self._i_heave = names.index('x_s') if 'x_s' in names else None
        self._i_theta = names.index('theta') if 'theta' in names else None

    def fill(self, out, stamp) -> None:
        """Write step outputs ``out`` (core StepOutputs) stamped ``stamp`` (builtin Time)."""
        force = out.force
        wheel_x = out.wheel_x
        wheel_y = out.wheel_y
        for j in range(len(self.wrenches)):
            w = self.wrenches[j]
            w.header.stamp = stamp
            w.wrench.force.z = -float(force[j])
            p = self.points[j]
            p.header.stamp = stamp
            p.point.x = float(wheel_x[j])
            p.point.y = self.track_y
            p.point.z = float(wheel_y[j])
        js = self.joint_state
        js.header.stamp = stamp
        js.position = out.x.tolist()
        js.velocity = out.xdot.tolist()
        heave = heave_v = heave_a = theta = theta_v = theta_a = 0.0
        if self._i_heave is not None:
            i = self._i_heave
            heave, heave_v, heave_a = float(out.x[i]), float(out.xdot[i]), float(out.xddot[i])
        if self._i_theta is not None:
            i = self._i_theta
            theta, theta_v, theta_a = float(out.x[i]), float(out.xdot[i]), float(out.xddot[i])
        acc = self.accel
        acc.header.stamp = stamp
        acc.accel.linear.z = heave_a
        acc.accel.angular.y = ros_pitch(theta_a)
        od = self.odom
        od.header.stamp = stamp
        pose = od.pose.pose
        pose.position.x = float(out.cg_x)
        pose.position.y = self.track_y
        pose.position.z = heave
        half = 0.5 * ros_pitch(theta)
        pose.orientation.y = math.sin(half)
        pose.orientation.w = math.cos(half)
        tw = od.twist.twist
        tw.linear.x = float(out.speed)
        tw.linear.z = heave_v
        tw.angular.y = ros_pitch(theta_v)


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
        self.msg = msg

    def fill(self, out, stamp) -> PointCloud2:
        """Write the footprints at ``out.wheel_x`` and ``out.force`` (the load is linear in F)."""
        per = self._dx.size
        d = self._data
        for j in range(self.n_wheels):
            rows = slice(j * per, (j + 1) * per)
            d[rows, 0] = out.wheel_x[j] + self._dx
            d[rows, 1] = self.track_y + self._dy
            d[rows, 2] = self._shape * out.force[j]
        self.msg.header.stamp = stamp
        self.msg.data = d.astype('<f8', copy=False).tobytes()
        return self.msg
