"""The 2.5D lite model: pymunk seen from above, the third dimension kinematic.

The plane of motion is the ground seen from above (pymunk, no gravity). The row of
modules is one rigid body. The limbs are light next to it (0.02 kg against 0.2 kg per
module) and their position-controlled motors never run out of torque, so they are
kinematic: every limb angle follows, in closed form, the same position controller as the
3D reference's motors (`servo_error`).

The third dimension is kinematic too. From the limb angles the model knows, at every
sub-step, how deep each support point reaches below the body: the S tips (deeper the more
the limb is down), the L feet (a fixed depth) and the two ends of the belly. The body rests
on the lower convex hull of those points under its centre of mass (pitch included; roll is
zero by the left/right mirror symmetry), and a vertical model adds gravity: the body flies
when its supports drop, or decelerate, faster than it can fall. The normal force (weight
plus vertical inertia) is shared by the points that touch the ground; a 1 mm contact
compliance makes the hand-over between S tips and L feet continuous while limbs move.

Ground friction acts only on loaded feet: force-capped constraints to the ground with
``max_force = mu * load``, shaped as the reference's rollers (a tip rolls freely along its
limb): an S tip grips only along the body's forward axis (a groove on the body, across
the row), an L foot only across its arm, tangential to the sweep (a groove on the body
along the arm; its ground point is a kinematic body that moves against the foot's motion
relative to the body, which is how the sweep pushes). One dynamic body with constraints to
infinitely heavy bodies keeps pymunk's iterative solver well conditioned (light limb bodies
on hip pivots did not converge).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk

from multiped_lite.robot import RobotSpec
from multiped_lite.sim.base import BodyPose, LiteSnapshot, Simulator, check_image_size
from multiped_lite.viz import render_lite

try:  # pymunk's C functions: its property setters cost more than the physics here
    from pymunk._chipmunk import lib as _cp
except ImportError:  # pragma: no cover - other pymunk builds
    _cp = None

GRAVITY = 9.81  # m/s^2
# The 3D reference's motors (PyBullet POSITION_CONTROL at 240 Hz, default gains): each
# physics step a joint moves by min(POSITION_GAIN * |error|, max speed / 240).
REFERENCE_HZ = 240
POSITION_GAIN = 0.1
CONTACT_COMPLIANCE_M = 0.001  # a point this close to the ground still shares the load
GROOVE_HALF_M = 0.5  # m, half length of the roller grooves
REST_SPEED = 1e-5  # m/s and rad/s: slower than this, with no loaded foot sweeping, at rest
SNAP_RAD = 1e-6  # rad: a limb this close to its target is at it
SWEEP_RATE = 0.02  # rad/s: an L limb slower than this (the servo's tail) no longer drives
PLAN_CACHE = 2048  # tick plans kept (a plan is a pure function of the state it starts from)


def servo_error(e0: np.ndarray, n: np.ndarray | float, max_step: float) -> np.ndarray:
    """Remaining |error| (rad) after `n` steps of the reference's position controller.

    Each step moves by ``min(POSITION_GAIN * |e|, max_step)``: linear at the speed limit
    while the error is large, then geometric. `n` may be fractional.

    >>> [round(float(e), 4) for e in servo_error(np.array(1.0), np.array([0, 10, 60]), 1 / 30)]
    [1.0, 0.6667, 0.0049]
    """
    e0 = np.abs(e0)
    knee = max_step / POSITION_GAIN
    m = np.maximum(0.0, np.ceil((e0 - knee) / max_step - 1e-12))  # steps at the speed limit
    n = np.asarray(n, dtype=float)
    lin = e0 - n * max_step
    geo = (e0 - m * max_step) * (1.0 - POSITION_GAIN) ** np.maximum(n - m, 0.0)
    return np.where(n <= m, lin, geo)


@dataclass
class _Plan:
    """Everything kinematic about one tick, computed before pymunk runs it."""

    angles: np.ndarray  # limb angles at the end of the tick
    z: float
    vz: float
    g0: float  # ground line z = g0 + g1 x in the body frame, end of the tick
    g1: float
    loads: np.ndarray  # per support point, end of the tick
    depth: np.ndarray
    px: np.ndarray
    caps: list  # per sub-step: friction cap of every constraint
    drive: list  # per sub-step: does a loaded L foot sweep?
    l_frames: list | None  # per sub-step: per L foot (groove a, groove b, foot, velocity)
    l_final: list | None  # L feet at rest at the end
    s_tips: list  # body-frame ground point of every S tip at the end
    s_moved: bool


class LiteSimulator(Simulator):
    """pymunk 2.5D model of the multiped (see the module docstring).

    Options: ``substeps`` of pymunk per control tick (default 20: 80 Hz at 0.25 s ticks;
    more are slower and closer to the reference), ``iterations`` of its solver, and
    ``mirror``. The robot is mirror-symmetric and one command drives both sides of a
    module, so its exact motion never leaves its axis. With ``mirror=True`` (the default)
    the model simulates the left half on a rail along the axis (the rail carries what the
    right half's mirrored forces would), exactly symmetric and twice as cheap. With
    ``mirror=False`` both halves are free in the plane; pymunk's sequential solver then
    turns the robot toward the side it solves first (measured: up to 2.4 degrees per 20
    cycles on SLSLSLSL at 30 iterations, the sign flips with the constraint order).
    """

    name = "lite"

    def __init__(
        self,
        spec: RobotSpec,
        *,
        substeps: int = 20,
        iterations: int | None = None,
        mirror: bool = True,
    ) -> None:
        super().__init__(spec)
        self.mirror = bool(mirror)
        if iterations is None:
            iterations = 10 if self.mirror else 30
        self._sides = (1,) if self.mirror else (1, -1)
        for k, v in (("substeps", substeps), ("iterations", iterations)):
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
                raise ValueError(f"LiteSimulator {k}={v!r} must be a positive integer")
        self.substeps, self.iterations = int(substeps), int(iterations)
        s = spec
        n = s.n_modules
        self._is_s = np.array(s.module_types) == "S"
        self._s_idx = np.flatnonzero(self._is_s)
        self._l_idx = np.flatnonzero(~self._is_s)
        xs = s.module_offsets_m()
        self._mod_x = xs - xs.mean()  # module centres from the centre of the row
        self._hip_y = s.module_width_m / 2
        self._mass = n * s.module_mass_kg + 2 * n * s.limb_mass_kg
        self._point_x0 = np.concatenate([self._mod_x, [s.body_length_m / 2, -s.body_length_m / 2]])
        self._kinds = tuple(s.pattern) + ("belly", "belly")
        self._l_depth = s.l_shank_length_m + s.l_foot_radius_m
        self._max_step = s.motor_speed_rad_s / REFERENCE_HZ
        self._dt = s.tick_s / self.substeps
        self._nref = np.arange(self.substeps + 1) * (s.tick_s * REFERENCE_HZ / self.substeps)
        self._nref_mid = self._nref[:-1] + 0.5 * (s.tick_s * REFERENCE_HZ / self.substeps)
        self._mod_range = np.arange(n)
        self._plans: dict = {}
        self.space: pymunk.Space | None = None
        self.reset()

    # --- world ---------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        """Rebuild the Space (cached impulses would make runs depend on history).

        The model has no randomness: `seed` is accepted for the protocol.
        """
        self.check_open()
        self._tear_down()
        s = self.spec
        n = s.n_modules
        space = pymunk.Space()
        space.iterations = self.iterations
        space.gravity = (0.0, 0.0)
        w, ln = s.module_width_m, s.body_length_m
        moment = n * s.module_mass_kg * (ln * ln + w * w) / 12.0
        moment += 2 * n * s.limb_mass_kg * (self._hip_y**2 + float(np.mean(self._mod_x**2)))
        if self.mirror:  # the left half; the right half's forces mirror its own
            body = pymunk.Body(self._mass / 2, math.inf)
            space.add(body)
            rail = pymunk.GrooveJoint(space.static_body, body, (-1e6, 0.0), (1e6, 0.0), (0, 0))
            space.add(rail)
        else:
            body = pymunk.Body(self._mass, moment)
            space.add(body)
        static = space.static_body
        self._feet: list[pymunk.GrooveJoint] = []  # per limb tip: left, right per module
        self._l_feet: list[pymunk.GrooveJoint] = []
        self._grounds: list[pymunk.Body] = []  # kinematic ground point of each L foot
        for i, t in enumerate(s.pattern):
            x = float(self._mod_x[i])
            for _side in self._sides:
                if t == "L":
                    ground = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
                    space.add(ground)
                    self._grounds.append(ground)
                    foot = pymunk.GrooveJoint(body, ground, (x, 0.0), (x, 1.0), (0.0, 0.0))
                    self._l_feet.append(foot)
                else:
                    foot = pymunk.GrooveJoint(
                        body, static, (x, -GROOVE_HALF_M), (x, GROOVE_HALF_M), (x, 0.0)
                    )
                foot.max_bias = 0.0  # friction: no position correction
                foot.max_force = 0.0
                space.add(foot)
                self._feet.append(foot)
        self._belly = []
        for bx in (ln / 2, -ln / 2):
            pj = pymunk.PivotJoint(body, static, (bx, 0.0), (bx, 0.0))
            pj.max_bias = 0.0
            pj.max_force = 0.0
            space.add(pj)
            self._belly.append(pj)
        self.space, self.body = space, body
        self._constraints = self._feet + self._belly
        k = len(self._sides)
        self._s_feet = [self._feet[k * i + j] for i in self._s_idx for j in range(k)]
        if _cp is not None:
            self._c_ptrs = [c._constraint for c in self._constraints]
            self._l_ptrs = [
                (f._constraint, g._body) for f, g in zip(self._l_feet, self._grounds, strict=True)
            ]
            self._s_ptrs = [c._constraint for c in self._s_feet]
            self._b_ptrs = [pj._constraint for pj in self._belly]
            self._body_ptr, self._space_ptr = body._body, space._space
        # rest pose: every limb at level 0, the body on its supports
        self._angles = self.level_table[:, 0].copy()
        self._targets = self._angles.copy()
        depth, px = self._support_points(self._angles[None, :])
        g0, g1 = self._support_line(px, depth)
        loads = self._share_loads(px, depth, g0, g1, np.array([self._mass * GRAVITY]))[0]
        self._z, self._vz = float(-g0[0]), 0.0
        self._g0, self._g1 = float(g0[0]), float(g1[0])
        self._loads, self._depth, self._px = loads, depth[0], px[0]
        self._applied: list | None = None
        self._apply_caps(self._friction_caps(loads[None, :], self._angles[None, :])[0])
        if len(self._l_idx):
            self._place_l_feet(self._l_frames(self._angles[None, self._l_idx], None)[0])
        self._reanchor(self._s_tip_points(self._angles))
        self._settled = True

    # --- kinematics of the third dimension ------------------------------------------
    def _support_points(self, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Depth below the body centre and forward offset of every support point, for
        limb angles of shape (k, n_modules); two (k, n_modules + 2) arrays."""
        s = self.spec
        k = angles.shape[0]
        depth = np.empty((k, s.n_modules + 2))
        px = np.repeat(self._point_x0[None, :], k, axis=0)
        if len(self._s_idx):
            a = angles[:, self._s_idx]
            # the lowest point of the capsule: its tip when down, its hip end when up
            depth[:, self._s_idx] = s.s_limb_length_m * np.maximum(np.sin(a), 0.0)
            depth[:, self._s_idx] += s.s_limb_radius_m
        if len(self._l_idx):
            depth[:, self._l_idx] = self._l_depth
            px[:, self._l_idx] += s.l_arm_length_m * np.sin(angles[:, self._l_idx])
        depth[:, -2:] = s.module_height_m / 2
        return depth, px

    @staticmethod
    def _support_line(px: np.ndarray, depth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The ground line z = g0 + g1 x (body frame) the body rests on, per row.

        The highest line below every point at the centre of mass (x = 0): a two-variable
        LP whose optimum is the lower-hull edge spanning x = 0. The line through any point
        behind and any point in front bounds it from above, so it is the lowest of those.
        """
        zp = -depth
        xi, xj = px[:, :, None], px[:, None, :]
        zi, zj = zp[:, :, None], zp[:, None, :]
        valid = (xi < 0) & (xj > 0)
        span = np.where(valid, xj - xi, 1.0)
        slope = (zj - zi) / span
        at0 = np.where(valid, zi - slope * xi, np.inf)
        k, p = depth.shape
        flat = at0.reshape(k, p * p)
        best = np.argmin(flat, axis=1)
        rows = np.arange(k)
        g0 = flat[rows, best]
        g1 = np.where(np.isfinite(g0), slope.reshape(k, p * p)[rows, best], 0.0)
        centre = np.where(np.abs(px) < 1e-12, zp, np.inf).min(axis=1)
        use_c = centre <= g0
        return np.where(use_c, centre, g0), np.where(use_c, 0.0, g1)

    @staticmethod
    def _share_loads(
        px: np.ndarray, depth: np.ndarray, g0: np.ndarray, g1: np.ndarray, normal: np.ndarray
    ) -> np.ndarray:
        """Normal force (N) on each support point: the points at the ground share `normal`.

        A share is linear in x, as on a flat compliant ground, and the shares balance the
        moment about the centre of mass; a point's weight fades out over
        CONTACT_COMPLIANCE_M of clearance.
        """
        clear = -depth - (g0[:, None] + g1[:, None] * px)
        w = np.clip(1.0 - clear * (1.0 / CONTACT_COMPLIANCE_M), 0.0, 1.0)
        wx = w * px
        sw, swx, swxx = w.sum(1), wx.sum(1), (wx * px).sum(1)
        det = sw * swxx - swx * swx
        ok = det > 1e-9 * sw * swxx
        det = np.where(ok, det, 1.0)
        alpha = np.where(ok, swxx / det, 1.0 / sw)
        beta = np.where(ok, -swx / det, 0.0)
        share = np.maximum(w * (alpha[:, None] + beta[:, None] * px), 0.0)
        return share * (normal / share.sum(1))[:, None]

    def _friction_caps(self, loads: np.ndarray, angles: np.ndarray) -> list:
        """Friction force caps (N) per constraint, tips (left, right) then the belly ends.

        mu * load, as the reference's friction law has it: two friction rows along fixed
        ground axes, each capped at mu * load (Bullet's pyramid), and a roller keeps of each
        row only its part across the limb. An S tip grips along the forward axis: mu * load;
        an L foot at sweep angle theta grips across its arm with up to
        mu * load * (|sin theta| + |cos theta|), 1 to 1.41 times mu * load.
        """
        s = self.spec
        n = s.n_modules
        k = len(self._sides)
        caps = np.empty((loads.shape[0], k * n + 2))
        mu = s.foot_friction * self.friction_factor  # exactly foot_friction when healthy
        half = 0.5 * mu * loads[:, :n]
        if len(self._l_idx):
            th = angles[:, self._l_idx]
            half[:, self._l_idx] *= np.abs(np.sin(th)) + np.abs(np.cos(th))
        for j in range(k):
            caps[:, j : k * n : k] = half
        caps[:, k * n :] = (k / 2) * s.body_friction * loads[:, n:]
        return caps.tolist()

    def _l_frames(self, theta: np.ndarray, rate: np.ndarray | None) -> list:
        """Body-frame data of every L foot for limb angles `theta` and rates `rate` (rad/s),
        both (k, n_L): per row, per foot (left, right per L module) a tuple of groove end a,
        groove end b, foot position, and the foot's velocity relative to the body."""
        s = self.spec
        a, hy, big = s.l_arm_length_m, self._hip_y, GROOVE_HALF_M
        k = len(self._sides)
        th = np.repeat(theta, k, axis=1)
        side = np.tile(np.array(self._sides, dtype=float), theta.shape[1])
        st, ct = np.sin(th), np.cos(th)
        fx = np.repeat(self._mod_x[self._l_idx], k) + a * st
        fy = side * (hy + a * ct)
        dy = side * ct  # (st, dy): along the arm, the roller's free direction
        if rate is None:
            ux = uy = np.zeros_like(fx)
        else:
            w = np.repeat(rate, k, axis=1) * a  # the foot moves across the arm
            ux, uy = w * ct, -w * side * st
        cols = np.stack(
            [fx - big * st, fy - big * dy, fx + big * st, fy + big * dy, fx, fy, ux, uy], -1
        ).tolist()
        return [[((r[0], r[1]), (r[2], r[3]), r[4], r[5], r[6], r[7]) for r in row] for row in cols]

    def _s_tip_points(self, angles: np.ndarray) -> list:
        s = self.spec
        out = []
        for i in self._s_idx:
            y = self._hip_y + s.s_limb_length_m * math.cos(float(angles[i]))
            out += [(float(self._mod_x[i]), side * y) for side in self._sides]
        return out

    def _plan(self, err0: np.ndarray, targets: np.ndarray) -> _Plan:
        """The kinematic side of a tick: limb angles, vertical motion, loads, friction caps
        and the L feet's frames at every sub-step (a pure function of the start state)."""
        ns, dt = self.substeps, self._dt
        moving = err0 != 0.0
        sign = np.sign(err0)[None, :]
        ref = targets[None, :] - sign * servo_error(
            err0[None, :], self._nref[:, None], self._max_step
        )
        depth, px = self._support_points(ref[1:])
        g0, g1 = self._support_line(px, depth)
        # vertical: the body follows its supports or flies under gravity
        m = self._mass
        z, vz = self._z, self._vz
        normal = [0.0] * ns
        zs_all = (-g0).tolist()
        for j in range(ns):
            zs = zs_all[j]
            zf = z + vz * dt - 0.5 * GRAVITY * dt * dt
            if zf <= zs:
                vz_new = (zs - z) / dt
                normal[j] = max(0.0, m * (GRAVITY + (vz_new - vz) / dt))
                z, vz = zs, vz_new
            else:
                z, vz = zf, vz - GRAVITY * dt
        if abs(vz) < REST_SPEED and z == zs_all[-1]:
            vz = 0.0
        loads = self._share_loads(px, depth, g0, g1, np.asarray(normal))
        mid = targets[None, :] - sign * servo_error(
            err0[None, :], self._nref_mid[:, None], self._max_step
        )
        caps = self._friction_caps(loads, mid)
        l_frames = l_final = None
        drive = [False] * ns
        if len(self._l_idx) and moving[self._l_idx].any():
            l_ref = ref[:, self._l_idx]
            l_rate = (l_ref[1:] - l_ref[:-1]) / dt
            l_mid = mid[:, self._l_idx]
            drive = (
                (np.abs(l_rate).max(axis=1) > SWEEP_RATE) & (loads[:, self._l_idx].max(axis=1) > 0)
            ).tolist()
            l_frames = self._l_frames(l_mid, l_rate)
            l_final = self._l_frames(l_ref[-1:], None)[0]
        return _Plan(
            angles=ref[-1].copy(),
            z=z,
            vz=vz,
            g0=float(g0[-1]),
            g1=float(g1[-1]),
            loads=loads[-1].copy(),
            depth=depth[-1].copy(),
            px=px[-1].copy(),
            caps=caps,
            drive=drive,
            l_frames=l_frames,
            l_final=l_final,
            s_tips=self._s_tip_points(ref[-1]),
            s_moved=bool(moving[self._s_idx].any()) if len(self._s_idx) else False,
        )

    def _friction_changed(self) -> None:
        """A friction fault: the caps follow from the next tick (plans hold caps: drop them)."""
        self._plans.clear()

    # --- pymunk side ---------------------------------------------------------------
    def _pose2(self) -> tuple[float, float, float]:
        if _cp is not None:
            p = _cp.cpBodyGetPosition(self._body_ptr)
            return p.x, p.y, _cp.cpBodyGetAngle(self._body_ptr)
        p = self.body.position
        return p.x, p.y, self.body.angle

    def _body_moving(self) -> bool:
        if _cp is not None:
            v = _cp.cpBodyGetVelocity(self._body_ptr)
            vx, vy, w = v.x, v.y, _cp.cpBodyGetAngularVelocity(self._body_ptr)
        else:
            (vx, vy), w = self.body.velocity, self.body.angular_velocity
        return abs(vx) > REST_SPEED or abs(vy) > REST_SPEED or abs(w) > REST_SPEED

    def _apply_caps(self, caps: list) -> None:
        if caps == self._applied:
            return
        if _cp is not None:
            prev = self._applied
            for k, (ptr, f) in enumerate(zip(self._c_ptrs, caps, strict=True)):
                if prev is None or prev[k] != f:
                    _cp.cpConstraintSetMaxForce(ptr, f)
        else:
            for c, f in zip(self._constraints, caps, strict=True):
                c.max_force = f
        self._applied = caps

    def _place_l_feet(self, frames: list) -> None:
        """Set the L feet for one sub-step: the groove along the arm (on the body) and the
        kinematic ground point under the foot, moving against the foot's own motion."""
        bx, by, ang = self._pose2()
        ca, sa = math.cos(ang), math.sin(ang)
        if _cp is not None:
            seta, setb = _cp.cpGrooveJointSetGrooveA, _cp.cpGrooveJointSetGrooveB
            setp, setv = _cp.cpBodySetPosition, _cp.cpBodySetVelocity
            for (joint, ground), (ga, gb, fx, fy, ux, uy) in zip(self._l_ptrs, frames, strict=True):
                seta(joint, ga)
                setb(joint, gb)
                setp(ground, (bx + ca * fx - sa * fy, by + sa * fx + ca * fy))
                setv(ground, (sa * uy - ca * ux, -(sa * ux + ca * uy)))
            return
        for joint, ground, (ga, gb, fx, fy, ux, uy) in zip(
            self._l_feet, self._grounds, frames, strict=True
        ):
            joint.groove_a, joint.groove_b = ga, gb
            ground.position = (bx + ca * fx - sa * fy, by + sa * fx + ca * fy)
            ground.velocity = (sa * uy - ca * ux, -(sa * ux + ca * uy))

    def _reanchor(self, s_tips: list) -> None:
        """Put the ground points of the S tips and the belly ends under them (lever arms)."""
        bx, by, ang = self._pose2()
        ca, sa = math.cos(ang), math.sin(ang)
        half = self.spec.body_length_m / 2
        world = [(bx + ca * x - sa * y, by + sa * x + ca * y) for x, y in s_tips]
        self._s_world = world
        self._set_s_anchors()
        ends = [(bx + ca * x, by + sa * x) for x in (half, -half)]
        if _cp is not None:
            _cp.cpPivotJointSetAnchorB(self._b_ptrs[0], ends[0])
            _cp.cpPivotJointSetAnchorB(self._b_ptrs[1], ends[1])
        else:
            self._belly[0].anchor_b, self._belly[1].anchor_b = ends

    def _set_s_anchors(self) -> None:
        world = self._s_world
        if _cp is not None:
            for ptr, p in zip(self._s_ptrs, world, strict=True):
                _cp.cpGrooveJointSetAnchorB(ptr, p)
        else:
            for c, p in zip(self._s_feet, world, strict=True):
                c.anchor_b = p

    # --- protocol ------------------------------------------------------------------
    def step(self, levels: np.ndarray) -> None:
        self.check_open()
        levels = np.asarray(levels, dtype=int)
        targets = self.level_table[self._mod_range, levels]
        err0 = targets - self._angles
        err0[np.abs(err0) < SNAP_RAD] = 0.0
        self._targets = targets
        if self._settled and not err0.any():
            self._angles = targets.copy()
            return
        key = (err0.tobytes(), targets.tobytes(), self._z, self._vz)
        plan = self._plans.get(key)
        if plan is None:
            plan = self._plan(err0, targets)
            if len(self._plans) >= PLAN_CACHE:
                self._plans.clear()
            self._plans[key] = plan
        stepped = False
        dt = self._dt
        frames = plan.l_frames
        for j, drive in enumerate(plan.drive):
            if not drive and not self._body_moving():
                continue
            stepped = True
            self._apply_caps(plan.caps[j])
            if frames is not None:
                self._place_l_feet(frames[j])
            if _cp is not None:
                _cp.cpSpaceStep(self._space_ptr, dt)
            else:
                self.space.step(dt)
        if stepped and not self._body_moving():
            self.body.velocity, self.body.angular_velocity = (0.0, 0.0), 0.0
        self._apply_caps(plan.caps[-1])
        if plan.l_final is not None:
            self._place_l_feet(plan.l_final)
        if stepped or plan.s_moved:
            self._reanchor(plan.s_tips)
        self._angles = plan.angles.copy()
        self._z, self._vz, self._g0, self._g1 = plan.z, plan.vz, plan.g0, plan.g1
        self._loads, self._depth, self._px = plan.loads, plan.depth, plan.px
        self._settled = plan.vz == 0.0 and not self._body_moving()

    def limb_angles(self) -> np.ndarray:
        return self._angles.copy()

    def body_pose(self) -> BodyPose:
        x, y, yaw = self._pose2()
        return BodyPose(float(x), float(y), float(self._z), float(yaw))

    # --- inspection and drawing -------------------------------------------------------
    def loads(self) -> np.ndarray:
        """Normal force (N) on each module's tips (both sides), then the belly's ends."""
        return np.array(self._loads, dtype=float)

    def snapshot(self) -> LiteSnapshot:
        """The robot's state for drawing (see `multiped_lite.viz`)."""
        s = self.spec
        bx, by, ang = self._pose2()
        ca, sa = math.cos(ang), math.sin(ang)

        def world(x: float, y: float) -> tuple[float, float]:
            return (bx + ca * x - sa * y, by + sa * x + ca * y)

        hips, tips = [], []
        for i, t in enumerate(s.pattern):
            a, x = float(self._angles[i]), float(self._mod_x[i])
            for side in (1, -1):
                if t == "S":
                    tip = (x, side * (self._hip_y + s.s_limb_length_m * math.cos(a)))
                else:
                    tip = (
                        x + s.l_arm_length_m * math.sin(a),
                        side * (self._hip_y + s.l_arm_length_m * math.cos(a)),
                    )
                hips.append(world(x, side * self._hip_y))
                tips.append(world(*tip))
        hl, hw = s.body_length_m / 2, s.module_width_m / 2
        corners = [world(x, y) for x, y in ((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw))]
        return LiteSnapshot(
            pose=self.body_pose(),
            pitch=-math.atan(self._g1),
            point_x=self._px.copy(),
            point_depth=self._depth.copy(),
            point_kind=self._kinds,
            point_load=self.loads(),
            angles=self._angles.copy(),
            hips_xy=np.array(hips),
            tips_xy=np.array(tips),
            body_corners=np.array(corners),
        )

    def render(self, width: int = 320, height: int = 240) -> np.ndarray:
        self.check_open()
        width, height = check_image_size((width, height), "render (width, height)")
        return render_lite(self.snapshot(), self.spec, width, height)

    def _tear_down(self) -> None:
        """Empty the old Space before it is dropped: left to the garbage collector, a Space
        and its bodies may be freed in either order, and chipmunk then reads freed memory
        (a segfault seen with torch loaded, `tests/test_ppo.py`)."""
        old = self.space
        if old is not None:
            old.remove(*old.constraints)
            old.remove(*old.shapes)
            old.remove(*old.bodies)
            self.space = None

    def close(self) -> None:
        super().close()
        self._tear_down()
        self._plans.clear()
