"""Prototype fix 2: PitchLite + the pitch moment of the ground friction.

All friction forces act at the ground, a body height z below the centre of mass: their sum
(m * a_x, read from the pymunk body's velocity change) pitches the body nose-up when it
pushes forward (a sweep under a short robot tips it over; on long robots it moves load from
the front feet to the rear ones while the body accelerates). This couples the horizontal
solve to the vertical one, so the vertical dynamics now run inside `step`, one sub-step at a
time, and the plan (cached) holds only the kinematics.
"""
from __future__ import annotations
import math
import numpy as np
from multiped_lite.sim import lite as L
from multiped_lite.sim.lite import servo_error
import pitchlite as P
from pitchlite import PitchLite

_cp = L._cp


class CoupledLite(PitchLite):
    couple = True

    def _kin(self, err0, targets):
        key = (err0.tobytes(), targets.tobytes())
        k = self._plans.get(key)
        if k is not None:
            return k
        ns, dt = self.substeps, self._dt
        moving = err0 != 0.0
        sign = np.sign(err0)[None, :]
        ref = targets[None, :] - sign * servo_error(err0[None, :], self._nref[:, None], self._max_step)
        depth, px = self._pts(ref)
        mid = targets[None, :] - sign * servo_error(err0[None, :], self._nref_mid[:, None], self._max_step)
        l_frames = l_final = None
        sweeping = [False] * ns
        if len(self._l_idx) and moving[self._l_idx].any():
            l_ref = ref[:, self._l_idx]
            l_rate = (l_ref[1:] - l_ref[:-1]) / dt
            sweeping = (np.abs(l_rate).max(axis=1) > L.SWEEP_RATE).tolist()
            l_frames = self._l_frames(mid[:, self._l_idx], l_rate)
            l_final = self._l_frames(l_ref[-1:], None)[0]
        k = dict(ref=ref, depth=depth, px=px, mid=mid, l_frames=l_frames, l_final=l_final, sweeping=sweeping,
                 s_tips=self._s_tip_points(ref[-1]),
                 s_moved=bool(moving[self._s_idx].any()) if len(self._s_idx) else False)
        if len(self._plans) >= L.PLAN_CACHE:
            self._plans.clear()
        self._plans[key] = k
        return k

    def _vel_x(self):
        v = _cp.cpBodyGetVelocity(self._body_ptr)
        a = _cp.cpBodyGetAngle(self._body_ptr)
        return v.x * math.cos(a) + v.y * math.sin(a)

    def step(self, levels):
        levels = np.asarray(levels, dtype=int)
        targets = self.level_table[self._mod_range, levels]
        err0 = targets - self._angles
        err0[np.abs(err0) < L.SNAP_RAD] = 0.0
        self._targets = targets
        if self._settled and not err0.any():
            self._angles = targets.copy()
            return
        kin = self._kin(err0, targets)
        ns, dt = self.substeps, self._dt
        depth, px = kin["depth"], kin["px"]
        base = self.spec.n_modules + 2
        z, vz, th, w = self._z, self._vz, self._th, self._w
        h = dt / P.INNER
        tau_f = getattr(self, "_tau_f", 0.0)
        frames = kin["l_frames"]
        self._sub_loads = []
        self._sub_th = []
        for j in range(ns):
            dd = (depth[j + 1] - depth[j]) / dt
            dx = (px[j + 1] - px[j]) / dt
            acc = 0.0
            for i in range(P.INNER):
                f = (i + 1) / P.INNER
                z, vz, th, w, F = self._inner_t(z, vz, th, w, depth[j] + f * dd * dt, px[j] + f * dx * dt, dd, dx, h, tau_f)
                acc = acc + F
            F = acc / P.INNER
            loads = F[:base].copy()
            if self.top_corners:
                loads[-2:] += F[base:]
            self._sub_loads.append(loads); self._sub_th.append(th)
            caps = self._friction_caps(loads[None, :], kin["mid"][j:j + 1])[0]
            drive = kin["sweeping"][j] and (loads[self._l_idx].max() > 0 if len(self._l_idx) else False)
            if not drive and not self._body_moving():
                tau_f = 0.0
                continue
            self._apply_caps(caps)
            if frames is not None:
                self._place_l_feet(frames[j])
            v0 = self._vel_x()
            _cp.cpSpaceStep(self._space_ptr, dt)
            ax = (self._vel_x() - v0) / dt
            tau_f = -self._mass * ax * max(z, 0.0) if self.couple else 0.0
        self._tau_f = tau_f
        if not self._body_moving():
            self.body.velocity, self.body.angular_velocity = (0.0, 0.0), 0.0
            self._tau_f = 0.0
        self._apply_caps(caps)
        if kin["l_final"] is not None:
            self._place_l_feet(kin["l_final"])
        self._reanchor(kin["s_tips"])
        self._angles = kin["ref"][-1].copy()
        q = self._q
        self._z, self._vz, self._th, self._w = q(z), q(vz), q(th), q(w)
        self._g0, self._g1 = -self._z, math.tan(self._th)
        self._loads, self._depth, self._px = loads, depth[-1, :base].copy(), px[-1, :base].copy()
        self._settled = False

    def _inner_t(self, z, vz, th, w, d, x, dd, dx, h, tau):
        # the friction moment enters as an extra angular velocity kick before the contact solve
        w = w + tau / self._I * h
        return self._inner(z, vz, th, w, d, x, dd, dx, h)
