"""The 3D reference model: PyBullet, real contacts, gravity and position-controlled motors.

The body is one multibody: module 1's box is the base, the other boxes are rigidly fixed
to it, and each module has two revolute limbs. S limbs turn about the forward axis (tip
down lifts the body); L limbs turn about the vertical axis (the foot sweeps). Left and right
limbs of a module get the same target in the spec's convention; their joint axes are
mirrored so the motions mirror each other.

Measured pitfalls this follows (DESIGN.md §1): the MLCP Dantzig solver (the default
solver makes the symmetric robot yaw); the world is rebuilt on every reset (bitwise
determinism); rendering (TinyRenderer) happens only when asked.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import sys

import numpy as np

from multiped_lite.robot import RobotSpec
from multiped_lite.sim.base import BodyPose, Simulator, check_image_size

PHYSICS_HZ = 240  # physics steps per simulated second
SETTLE_S = 0.5  # simulated seconds the robot settles at reset before tick 0
# Friction scaling in each limb's own frame (x, y, z). Limb tips roll freely along the
# limb (y), like a small roller: a straight limb's tip slides sideways when the limb swings
# down under load and an L foot slides along its arm as the arm sweeps. With Bullet's
# box-shaped (pyramid) friction, such sliding gives heading-dependent torques that turn
# a symmetric gait to 45 degrees within 50 cycles (measured); rollers remove the artefact.
GLOBAL_CFM = 1e-6  # constraint softness of the MLCP Dantzig solver
S_TIP_ROLLER = (1.0, 0.0, 0.0)
L_FOOT_ROLLER = (1.0, 0.0, 1.0)

_COLORS = {"body": (0.75, 0.75, 0.78, 1), "S": (0.20, 0.45, 0.85, 1), "L": (0.90, 0.50, 0.15, 1)}


@contextlib.contextmanager
def _quiet(streams=("stdout",)):
    """Silence what PyBullet's C code prints (on stdout it would corrupt `--json` output)."""
    try:
        fds = [getattr(sys, f"__{name}__").fileno() for name in streams]
    except (AttributeError, OSError, ValueError):  # no real file descriptors (embedded)
        yield
        return
    libc = ctypes.CDLL(None)
    for name in streams:
        getattr(sys, f"__{name}__").flush()
    saved = [os.dup(fd) for fd in fds]
    with open(os.devnull, "w") as devnull:
        for fd in fds:
            os.dup2(devnull.fileno(), fd)
        try:
            yield
        finally:
            libc.fflush(None)
            for fd, keep in zip(fds, saved, strict=True):
                os.dup2(keep, fd)
                os.close(keep)


def _import_pybullet():
    try:
        with _quiet(("stdout", "stderr")):
            import pybullet
            from pybullet_utils import bullet_client
    except ImportError as e:  # pragma: no cover - depends on the install
        raise ImportError(
            "the 'bullet' simulator needs PyBullet: pip install pybullet "
            "(or pip install multiped-lite, which depends on it)"
        ) from e
    return pybullet, bullet_client


def check_display() -> None:
    """A RuntimeError unless a PyBullet window can open: on Linux and other X11 systems
    PyBullet's GUI ends the whole process (no exception) when there is no X display."""
    if sys.platform in ("darwin", "win32"):
        return
    display = os.environ.get("DISPLAY")
    if not display:
        raise RuntimeError(
            "gui=True needs a display (DISPLAY is not set): use gui=False, the default, "
            "and render_mode='rgb_array' to see the robot"
        )
    import ctypes.util

    try:
        x11 = ctypes.CDLL(ctypes.util.find_library("X11") or "libX11.so.6")
    except OSError:  # no Xlib to ask: let PyBullet try
        return
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    handle = x11.XOpenDisplay(display.encode())
    if not handle:
        raise RuntimeError(f"gui=True needs a display: cannot open DISPLAY={display!r}")
    x11.XCloseDisplay(handle)


class BulletSimulator(Simulator):
    """PyBullet model of the multiped (`DIRECT` mode unless ``gui=True``)."""

    name = "bullet"

    def __init__(self, spec: RobotSpec, *, gui: bool = False) -> None:
        super().__init__(spec)
        if not isinstance(gui, bool | np.bool_):
            raise TypeError(f"gui={gui!r} must be True or False")
        if gui:
            check_display()
        self._p, bc = _import_pybullet()
        mode = self._p.GUI if gui else self._p.DIRECT
        with _quiet():
            self._client = bc.BulletClient(connection_mode=mode)
        self._robot = -1
        self._substeps = max(1, round(spec.tick_s * PHYSICS_HZ))
        self._centre = float(spec.module_offsets_m().mean())  # row centre from module 1
        self.reset()

    # --- world ---------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        self.check_open()
        pb, c = self._p, self._client
        c.resetSimulation()
        c.setGravity(0, 0, -9.81)
        with _quiet():
            c.setPhysicsEngineParameter(
                fixedTimeStep=1.0 / PHYSICS_HZ,
                numSolverIterations=50,
                constraintSolverType=pb.CONSTRAINT_SOLVER_LCP_DANTZIG,
                globalCFM=GLOBAL_CFM,
                deterministicOverlappingPairs=1,
            )
        plane = c.createCollisionShape(pb.GEOM_PLANE)
        ground = c.createMultiBody(0, plane)
        c.changeDynamics(ground, -1, lateralFriction=1.0)
        self._robot = self._build()
        self._targets = self.level_table[:, 0].copy()
        for m, j in enumerate(self._joint_ids):
            c.resetJointState(self._robot, j, float(self._targets[m // 2]))
        self._drive(self._targets)
        for _ in range(round(SETTLE_S * PHYSICS_HZ)):
            c.stepSimulation()

    def _build(self) -> int:
        """The robot: module 1's box is the base, modules 2..n are fixed links, then limbs."""
        pb, c, s = self._p, self._client, self.spec
        xs = s.module_offsets_m()
        half = [s.module_length_m / 2, s.module_width_m / 2, s.module_height_m / 2]
        box_col = c.createCollisionShape(pb.GEOM_BOX, halfExtents=half)
        box_vis = c.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=_COLORS["body"])
        shapes = {side: {t: self._limb_shapes(t, side) for t in "SL"} for side in (1, -1)}
        # Links in depth-first order (PyBullet reorders them so otherwise): module 1's
        # limbs, then for each further module its box (fixed to module 1) and its limbs.
        # A parent index p means the base for 0 and link p-1 otherwise.
        mass, col, vis, pos, parent, kind, axis = [], [], [], [], [], [], []
        joints, hip_y = [], s.module_width_m / 2
        for i, t in enumerate(s.pattern):
            box = 0
            if i > 0:
                mass.append(s.module_mass_kg)
                col.append(box_col)
                vis.append(box_vis)
                pos.append([xs[i], 0.0, 0.0])
                parent.append(0)
                kind.append(pb.JOINT_FIXED)
                axis.append([0, 0, 1])
                box = len(mass)  # parent index of this box's children
            for side in (1, -1):  # left (+y), right (-y)
                cs, vs = shapes[side][t]
                joints.append(len(mass))
                mass.append(s.limb_mass_kg)
                col.append(cs)
                vis.append(vs)
                pos.append([0.0, side * hip_y, 0.0])
                parent.append(box)
                kind.append(pb.JOINT_REVOLUTE)
                # mirrored axes: the same positive angle means tip down (S) or foot
                # toward the front (L) on both sides
                axis.append([-side, 0, 0] if t == "S" else [0, 0, -side])
        k = len(mass)
        if "L" in s.pattern:  # resting on the L feet
            z0 = s.l_shank_length_m + s.l_foot_radius_m + 0.002
        else:  # no L feet: the belly rests on the ground
            z0 = s.module_height_m / 2 + 0.002
        body = c.createMultiBody(
            baseMass=s.module_mass_kg,
            baseCollisionShapeIndex=box_col,
            baseVisualShapeIndex=box_vis,
            basePosition=[-self._centre, 0, z0],
            linkMasses=mass,
            linkCollisionShapeIndices=col,
            linkVisualShapeIndices=vis,
            linkPositions=pos,
            linkOrientations=[[0, 0, 0, 1]] * k,
            linkInertialFramePositions=[[0, 0, 0]] * k,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * k,
            linkParentIndices=parent,
            linkJointTypes=kind,
            linkJointAxis=axis,
        )
        for j, p in enumerate(parent):  # the order must be the one built
            if c.getJointInfo(body, j)[16] != p - 1:
                raise RuntimeError("PyBullet reordered the robot's links")
        self._joint_ids = joints
        for j in [-1] + [j for j in range(k) if kind[j] == pb.JOINT_FIXED]:
            c.changeDynamics(body, j, lateralFriction=s.body_friction)
        for m, j in enumerate(self._joint_ids):
            slip = S_TIP_ROLLER if s.pattern[m // 2] == "S" else L_FOOT_ROLLER
            c.changeDynamics(
                body, j, lateralFriction=self._foot_friction(), anisotropicFriction=slip
            )
        return body

    def _foot_friction(self) -> float:
        return self.spec.foot_friction * self.friction_factor  # exact when healthy (x 1.0)

    def _friction_changed(self) -> None:
        """A friction fault: the feet's lateral friction changes at once (mid-run too)."""
        if self._client is None or self._robot < 0:
            return
        for j in self._joint_ids:
            self._client.changeDynamics(self._robot, j, lateralFriction=self._foot_friction())

    def _limb_shapes(self, t: str, side: int) -> tuple[int, int]:
        """Collision and visual shape of one limb in its hip frame (at angle 0)."""
        pb, c, s = self._p, self._client, self.spec
        color = _COLORS[t]
        if t == "S":
            r, ln = s.s_limb_radius_m, s.s_limb_length_m
            q = c.getQuaternionFromEuler([math.pi / 2, 0, 0])  # capsule along y
            kinds = [pb.GEOM_CAPSULE, pb.GEOM_SPHERE]
            kw = dict(
                radii=[r, r],
                lengths=[ln, 0],
                halfExtents=[[0, 0, 0]] * 2,
                fileNames=["", ""],
                meshScales=[[1, 1, 1]] * 2,
                planeNormals=[[0, 0, 1]] * 2,
            )
            frames = [[0, side * ln / 2, 0], [0, side * ln, 0]]
            orns = [q, [0, 0, 0, 1]]
        else:
            a, h, fr = s.l_arm_length_m, s.l_shank_length_m, s.l_foot_radius_m
            w = 0.006  # half thickness of arm and shank
            kinds = [pb.GEOM_BOX, pb.GEOM_BOX, pb.GEOM_SPHERE]
            kw = dict(
                radii=[0, 0, fr],
                lengths=[0, 0, 0],
                halfExtents=[[w, a / 2, w], [w, w, h / 2], [0, 0, 0]],
                fileNames=["", "", ""],
                meshScales=[[1, 1, 1]] * 3,
                planeNormals=[[0, 0, 1]] * 3,
            )
            frames = [[0, side * a / 2, 0], [0, side * a, -h / 2], [0, side * a, -h]]
            orns = [[0, 0, 0, 1]] * 3
        col = c.createCollisionShapeArray(
            kinds, collisionFramePositions=frames, collisionFrameOrientations=orns, **kw
        )
        vis = c.createVisualShapeArray(
            kinds,
            visualFramePositions=frames,
            visualFrameOrientations=orns,
            rgbaColors=[color] * len(kinds),
            **kw,
        )
        return col, vis

    def _drive(self, targets: np.ndarray) -> None:
        c, s = self._client, self.spec
        for m, j in enumerate(self._joint_ids):
            c.setJointMotorControl2(
                self._robot,
                j,
                self._p.POSITION_CONTROL,
                targetPosition=float(targets[m // 2]),
                force=s.motor_torque_nm,
                maxVelocity=s.motor_speed_rad_s,
            )

    # --- protocol ------------------------------------------------------------------
    def step(self, levels: np.ndarray) -> None:
        self.check_open()
        levels = np.asarray(levels, dtype=int)
        self._targets = self.level_table[np.arange(self.spec.n_modules), levels]
        self._drive(self._targets)
        for _ in range(self._substeps):
            self._client.stepSimulation()

    def limb_angles(self) -> np.ndarray:
        self.check_open()
        states = self._client.getJointStates(self._robot, self._joint_ids[0::2])
        return np.array([st[0] for st in states])

    def body_pose(self) -> BodyPose:
        self.check_open()
        (x, y, z), q = self._client.getBasePositionAndOrientation(self._robot)
        rot = self._client.getMatrixFromQuaternion(q)  # row-major 3x3
        d = self._centre  # the row centre lies at (d, 0, 0) in module 1's frame
        yaw = self._client.getEulerFromQuaternion(q)[2]
        return BodyPose(float(x + rot[0] * d), float(y + rot[3] * d), float(z + rot[6] * d), yaw)

    def render(self, width: int = 320, height: int = 240) -> np.ndarray:
        self.check_open()
        width, height = check_image_size((width, height), "render (width, height)")
        c, s = self._client, self.spec
        pose = self.body_pose()
        view = c.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=[pose.x, pose.y, 0.03],
            distance=max(0.5, 1.3 * s.body_length_m),
            yaw=40.0,
            pitch=-25.0,
            roll=0.0,
            upAxisIndex=2,
        )
        proj = c.computeProjectionMatrixFOV(fov=50, aspect=width / height, nearVal=0.01, farVal=20)
        _, _, rgba, _, _ = c.getCameraImage(
            width, height, view, proj, renderer=self._p.ER_TINY_RENDERER, shadow=0
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()

    def close(self) -> None:
        super().close()
        if self._client is not None:
            try:
                self._client.disconnect()
            except Exception:  # already gone
                pass
            self._client = None
