"""Prototype fix: a dynamic pitch (and height) for the lite model's vertical model.

The shipped lite model makes the body height ballistic but its PITCH kinematic: at every
sub-step the body lies on the lower hull of its support points (instant, no inertia).
PitchLite gives the body two vertical degrees of freedom with inertia, (z, pitch), exact
rotation, gravity and compliant unilateral contacts at the support points (penalty spring +
damper, contact compliance ~1 mm under the whole weight), integrated at 240 Hz inside each
sub-step. The normal force on each point comes out of the contacts (it replaces the
compliance share `_share_loads`); friction caps, L drive and the pymunk plane are unchanged.
Two more support points: the top corners of the end faces (a short robot can stand on end).
"""
from __future__ import annotations
import math
import numpy as np
from multiped_lite.sim import lite as L
from multiped_lite.sim.lite import LiteSimulator, _Plan, servo_error

CONTACT_DELTA = 0.001   # m: the whole weight on one point compresses it this much
ZETA = 1.0              # damping ratio of that contact
INNER = 3               # integration steps per sub-step (20 sub-steps -> 240 Hz)
QZ = 1e-9               # state quantum (m, rad, m/s, rad/s): makes periodic gaits repeat bitwise


class PitchLite(LiteSimulator):
    top_corners = True

    def _consts(self):
        s = self.spec
        n = s.n_modules
        m = self._mass
        self._k = m * L.GRAVITY / CONTACT_DELTA
        self._c = 2 * ZETA * math.sqrt(self._k * m)
        # pitch inertia about the centre of mass (boxes + limbs as points at their hips)
        ln, h = s.module_length_m, s.module_height_m
        self._I = n * s.module_mass_kg * (ln * ln + h * h) / 12 + n * s.module_mass_kg * float(np.mean(self._mod_x ** 2))
        self._I += 2 * n * s.limb_mass_kg * float(np.mean(self._mod_x ** 2))

    def __init__(self, spec, **kw):
        super().__init__(spec, **kw)

    # support points: the shipped ones (+ the two top corners of the end faces)
    def _pts(self, angles):
        depth, px = self._support_points(angles)
        if self.top_corners:
            k = angles.shape[0]
            half, hh = self.spec.body_length_m / 2, self.spec.module_height_m / 2
            depth = np.concatenate([depth, np.full((k, 2), -hh)], axis=1)
            px = np.concatenate([px, np.tile([half, -half], (k, 1))], axis=1)
        return depth, px

    def reset(self, seed=None):
        super().reset(seed)
        self._consts()
        # settle (z, pitch) statically: start from the hull pose and let the dynamics settle
        depth, px = self._pts(self._angles[None, :])
        g0, g1 = self._support_line(depth=depth, px=px)
        self._z, self._vz = float(-g0[0]), 0.0
        self._th, self._w = float(math.atan(g1[0])), 0.0
        self._settle(depth[0], px[0], 240)
        self._th_ref = self._th

    def _settle(self, depth, px, steps):
        h = 1.0 / 240
        z, vz, th, w = self._z, self._vz, self._th, self._w
        for _ in range(steps):
            z, vz, th, w, F = self._inner(z, vz, th, w, depth, px, np.zeros_like(depth), np.zeros_like(px), h)
        self._z, self._vz, self._th, self._w = self._q(z), self._q(vz), self._q(th), self._q(w)

    @staticmethod
    def _q(v):
        return round(v / QZ) * QZ

    def _inner(self, z, vz, th, w, d, x, dd, dx, h):
        """One implicit-Euler step of (z, pitch) with penalty contacts (stable at any stiffness)."""
        c, s = math.cos(th), math.sin(th)
        hgt = z - d * c - x * s
        F = np.zeros_like(hgt)
        act = hgt < 0
        m, I, k, cd = self._mass, self._I, self._k, self._c
        vz_n, w_n = vz - L.GRAVITY * h, w
        for _ in range(3):
            if not act.any():
                vz_n, w_n = vz - L.GRAVITY * h, w
                break
            jt = d[act] * s - x[act] * c
            b = -dd[act] * c - dx[act] * s
            hg = hgt[act]
            ce = cd + k * h
            a11 = m / h + ce * act.sum()
            a12 = ce * jt.sum()
            a22 = I / h + ce * (jt * jt).sum()
            base = -k * hg - ce * b
            r1 = m * vz / h - m * L.GRAVITY + base.sum()
            r2 = I * w / h + (jt * base).sum()
            det = a11 * a22 - a12 * a12
            vz_n = (r1 * a22 - r2 * a12) / det
            w_n = (a11 * r2 - a12 * r1) / det
            Fa = base - ce * (vz_n + jt * w_n)
            if (Fa >= 0).all():
                F[act] = Fa
                break
            idx = np.flatnonzero(act)
            act[idx[Fa < 0]] = False
        z += vz_n * h
        th += w_n * h
        return z, vz_n, th, w_n, F

    def _vertical(self, depth, px, z, vz, th, w, dt, h):
        ns = depth.shape[0] - 1
        loads_full = np.zeros((ns, depth.shape[1]))
        th_sub, w_sub = [], []
        for j in range(ns):
            dd = (depth[j + 1] - depth[j]) / dt
            dx = (px[j + 1] - px[j]) / dt
            acc = 0.0
            for i in range(INNER):
                f = (i + 1) / INNER
                z, vz, th, w, F = self._inner(z, vz, th, w, depth[j] + f * dd * dt, px[j] + f * dx * dt, dd, dx, h)
                acc = acc + F
            loads_full[j] = acc / INNER
            th_sub.append(th)
            w_sub.append(w)
        return z, vz, th, w, loads_full, th_sub, w_sub

    def _plan(self, err0, targets):
        ns, dt = self.substeps, self._dt
        moving = err0 != 0.0
        sign = np.sign(err0)[None, :]
        ref = targets[None, :] - sign * servo_error(err0[None, :], self._nref[:, None], self._max_step)
        depth, px = self._pts(ref)  # ns + 1 rows, row 0 = start
        npnt = depth.shape[1]
        z, vz, th, w = self._z, self._vz, self._th, self._w
        h = dt / INNER
        z, vz, th, w, loads_full, th_sub, w_sub = self._vertical(depth, px, z, vz, th, w, dt, h)
        z, vz, th, w = self._q(z), self._q(vz), self._q(th), self._q(w)
        base = self.spec.n_modules + 2
        loads = loads_full[:, :base].copy()
        if self.top_corners:  # top corners' loads act at the belly ends
            loads[:, -2:] += loads_full[:, base:]
        mid = targets[None, :] - sign * servo_error(err0[None, :], self._nref_mid[:, None], self._max_step)
        caps = self._friction_caps(loads, mid)
        l_frames = l_final = None
        drive = [False] * ns
        if len(self._l_idx) and moving[self._l_idx].any():
            l_ref = ref[:, self._l_idx]
            l_rate = (l_ref[1:] - l_ref[:-1]) / dt
            l_mid = mid[:, self._l_idx]
            drive = ((np.abs(l_rate).max(axis=1) > L.SWEEP_RATE) & (loads[:, self._l_idx].max(axis=1) > 0)).tolist()
            l_frames = self._l_frames(l_mid, l_rate)
            l_final = self._l_frames(l_ref[-1:], None)[0]
        pl = _Plan(angles=ref[-1].copy(), z=z, vz=vz, g0=-z, g1=math.tan(th), loads=loads[-1].copy(),
                   depth=depth[-1, :base].copy(), px=px[-1, :base].copy(), caps=caps, drive=drive,
                   l_frames=l_frames, l_final=l_final, s_tips=self._s_tip_points(ref[-1]),
                   s_moved=bool(moving[self._s_idx].any()) if len(self._s_idx) else False)
        pl.th, pl.w = th, w
        pl.sub_loads, pl.sub_th, pl.sub_w = loads, th_sub, w_sub
        return pl

    def step(self, levels):
        levels = np.asarray(levels, dtype=int)
        targets = self.level_table[self._mod_range, levels]
        err0 = targets - self._angles
        err0[np.abs(err0) < L.SNAP_RAD] = 0.0
        self._targets = targets
        if self._settled and not err0.any():
            self._angles = targets.copy()
            return
        key = (err0.tobytes(), targets.tobytes(), self._z, self._vz, self._th, self._w)
        plan = self._plans.get(key)
        if plan is None:
            plan = self._plan(err0, targets)
            if len(self._plans) >= L.PLAN_CACHE:
                self._plans.clear()
            self._plans[key] = plan
        self._run_plan(plan)
        self._th, self._w = plan.th, plan.w
        self._settled = plan.vz == 0.0 and plan.w == 0.0 and not self._body_moving()

    def _run_plan(self, plan):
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
            L._cp.cpSpaceStep(self._space_ptr, dt)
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

    def pitch_deg(self):
        return math.degrees(self._th)
