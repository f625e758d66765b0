"""Prototype fix 3: PitchLite + the horizontal slip of contact points from the pitch rate.

A point at depth d below the centre of mass moves horizontally at -omega * (d cos th + x sin th)
when the body pitches at omega (nose-down positive): when the nose rises, the feet under the
body slide forward and their friction pushes the body back (and the other way round). The
shipped model, whose pitch has no rate, has no such force. Here every S tip gets a kinematic
ground point (as the L feet already have) whose velocity carries this slip; the L feet's ground
points get it added to their sweep velocity. The vertical plan stays precomputed and cached.
"""
from __future__ import annotations
import math
import numpy as np
import pymunk
from multiped_lite.sim import lite as L
import pitchlite as P
from pitchlite import PitchLite

_cp = L._cp


class SlipLite(PitchLite):
    slip = True

    def reset(self, seed=None):
        super().reset(seed)
        space, body = self.space, self.body
        k = len(self._sides)
        self._s_grounds = []
        new_s = []
        for i in self._s_idx:
            x = float(self._mod_x[i])
            for j in range(k):
                old = self._feet[k * i + j]
                space.remove(old)
                g = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
                space.add(g)
                c = pymunk.GrooveJoint(body, g, (x, -L.GROOVE_HALF_M), (x, L.GROOVE_HALF_M), (0.0, 0.0))
                c.max_bias = 0.0
                c.max_force = 0.0
                space.add(c)
                self._feet[k * i + j] = c
                self._s_grounds.append(g)
                new_s.append(c)
        self._s_feet = new_s
        self._constraints = self._feet + self._belly
        self._c_ptrs = [c._constraint for c in self._constraints]
        self._s_ptrs = [c._constraint for c in self._s_feet]
        self._sg_ptrs = [g._body for g in self._s_grounds]
        self._applied = None
        self._apply_caps(self._friction_caps(self._loads[None, :], self._angles[None, :])[0])
        self._reanchor(self._s_tip_points(self._angles))
        self._upitch = None

    def _set_s_anchors(self):
        if not hasattr(self, "_sg_ptrs"):
            return super()._set_s_anchors()
        for ptr, p in zip(self._sg_ptrs, self._s_world):
            _cp.cpBodySetPosition(ptr, p)
            _cp.cpBodySetVelocity(ptr, (0.0, 0.0))

    def _plan(self, err0, targets):
        pl = super()._plan(err0, targets)
        # pitch slip of each support point per sub-step (body-frame x velocity of the contact)
        ns = self.substeps
        sign = np.sign(err0)[None, :]
        mid = targets[None, :] - sign * L.servo_error(err0[None, :], self._nref_mid[:, None], self._max_step)
        depth, px = self._pts(mid)
        th = np.array(pl.sub_th); w = np.array(pl.sub_w)
        u = -w[:, None] * (depth * np.cos(th)[:, None] + px * np.sin(th)[:, None])
        base = self.spec.n_modules + 2
        u = u[:, :base]
        loaded = pl.sub_loads > 0
        pl.u_pitch = u.tolist()
        pl.slip_drive = ((np.abs(u) > 1e-4) & loaded).any(axis=1).tolist()
        return pl

    def _run_plan(self, plan):
        if not self.slip:
            return super()._run_plan(plan)
        dt = self._dt
        frames = plan.l_frames
        stepped = False
        k = len(self._sides)
        s_cols = [int(i) for i in self._s_idx]
        l_cols = [int(i) for i in self._l_idx]
        for j, drive in enumerate(plan.drive):
            sd = plan.slip_drive[j]
            if not drive and not sd and not self._body_moving():
                continue
            stepped = True
            self._apply_caps(plan.caps[j])
            u = plan.u_pitch[j]
            bx, by, ang = self._pose2()
            ca, sa = math.cos(ang), math.sin(ang)
            if frames is not None or l_cols:
                fr = frames[j] if frames is not None else None
                if fr is None:
                    fr = self._l_frames(self._angles[None, self._l_idx], None)[0]
                fr2 = []
                for n_, (ga, gb, fx, fy, ux, uy) in enumerate(fr):
                    fr2.append((ga, gb, fx, fy, ux + u[l_cols[n_ // k]], uy))
                self._place_l_feet(fr2)
            for n_, ptr in enumerate(self._sg_ptrs):
                vx = -u[s_cols[n_ // k]]
                _cp.cpBodySetVelocity(ptr, (ca * vx, sa * vx))
            _cp.cpSpaceStep(self._space_ptr, dt)
        if stepped and not self._body_moving():
            self.body.velocity, self.body.angular_velocity = (0.0, 0.0), 0.0
        self._apply_caps(plan.caps[-1])
        if plan.l_final is not None:
            self._place_l_feet(plan.l_final)
        self._reanchor(plan.s_tips)
        self._angles = plan.angles.copy()
        self._z, self._vz, self._g0, self._g1 = plan.z, plan.vz, plan.g0, plan.g1
        self._loads, self._depth, self._px = plan.loads, plan.depth, plan.px
