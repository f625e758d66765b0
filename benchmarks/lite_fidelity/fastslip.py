"""SlipLite with the costs cut: the vertical integration in scalar Python over the points near
the ground, and everything per sub-step (L frames with slip, S ground velocities) precomputed in
the cached plan. Same model as sliplite.SlipLite (speeds equal to ~1e-6)."""
from __future__ import annotations
import math
import numpy as np
from multiped_lite.sim import lite as L
import pitchlite as P
from sliplite import SlipLite

_cp = L._cp
G = L.GRAVITY


class FastSlipLite(SlipLite):
    def _vertical(self, depth, px, z, vz, th, w, dt, h):
        """PitchLite._vertical on Python lists, points far above the ground skipped."""
        ns, npnt = depth.shape[0] - 1, depth.shape[1]
        D, X = depth.tolist(), px.tolist()
        m, I, k, cd = self._mass, self._I, self._k, self._c
        ce = cd + k * h
        inner = P.INNER
        loads_full = np.zeros((ns, npnt))
        th_sub, w_sub = [], []
        for j in range(ns):
            d0, d1, x0, x1 = D[j], D[j + 1], X[j], X[j + 1]
            dd = [(b - a) / dt for a, b in zip(d0, d1)]
            dx = [(b - a) / dt for a, b in zip(x0, x1)]
            acc = [0.0] * npnt
            for it in range(inner):
                f = (it + 1) / inner
                c, s = math.cos(th), math.sin(th)
                act = []
                for i in range(npnt):
                    di = d0[i] + f * (d1[i] - d0[i])
                    xi = x0[i] + f * (x1[i] - x0[i])
                    hg = z - di * c - xi * s
                    if hg < 0.0:
                        act.append((i, hg, di * s - xi * c, -dd[i] * c - dx[i] * s))
                vz_n, w_n = vz - G * h, w
                for _ in range(3):
                    if not act:
                        vz_n, w_n = vz - G * h, w
                        break
                    a12 = a22 = r1b = r2b = 0.0
                    for i, hg, jt, b in act:
                        base = -k * hg - ce * b
                        a12 += jt; a22 += jt * jt; r1b += base; r2b += jt * base
                    a11 = m / h + ce * len(act)
                    a12 *= ce
                    a22 = I / h + ce * a22
                    r1 = m * vz / h - m * G + r1b
                    r2 = I * w / h + r2b
                    det = a11 * a22 - a12 * a12
                    vz_n = (r1 * a22 - r2 * a12) / det
                    w_n = (a11 * r2 - a12 * r1) / det
                    keep = []
                    for i, hg, jt, b in act:
                        fa = -k * hg - ce * b - ce * (vz_n + jt * w_n)
                        if fa >= 0.0:
                            keep.append((i, hg, jt, b, fa))
                    if len(keep) == len(act):
                        for i, hg, jt, b, fa in keep:
                            acc[i] += fa
                        break
                    act = [t[:4] for t in keep]
                z += vz_n * h; th += w_n * h; vz, w = vz_n, w_n
            loads_full[j] = acc
            loads_full[j] /= inner
            th_sub.append(th)
            w_sub.append(w)
        return z, vz, th, w, loads_full, th_sub, w_sub

    def _inner(self, z, vz, th, w, d, x, dd, dx, h):
        c, s = math.cos(th), math.sin(th)
        m, I, k, cd = self._mass, self._I, self._k, self._c
        ce = cd + k * h
        act = []
        for i in range(len(d)):
            hg = z - d[i] * c - x[i] * s
            if hg < 0.0:
                act.append((i, hg, d[i] * s - x[i] * c, -dd[i] * c - dx[i] * s))
        F = [0.0] * len(d)
        vz_n, w_n = vz - G * h, w
        for _ in range(3):
            if not act:
                vz_n, w_n = vz - G * h, w
                break
            a12 = a22 = r1b = r2b = 0.0
            for i, hg, jt, b in act:
                base = -k * hg - ce * b
                a12 += jt; a22 += jt * jt; r1b += base; r2b += jt * base
            a11 = m / h + ce * len(act)
            a12 *= ce
            a22 = I / h + ce * a22
            r1 = m * vz / h - m * G + r1b
            r2 = I * w / h + r2b
            det = a11 * a22 - a12 * a12
            vz_n = (r1 * a22 - r2 * a12) / det
            w_n = (a11 * r2 - a12 * r1) / det
            keep = []
            for i, hg, jt, b in act:
                fa = -k * hg - ce * b - ce * (vz_n + jt * w_n)
                if fa >= 0.0:
                    keep.append((i, hg, jt, b, fa))
            if len(keep) == len(act):
                for i, hg, jt, b, fa in keep:
                    F[i] = fa
                break
            act = [t[:4] for t in keep]
        return z + vz_n * h, vz_n, th + w_n * h, w_n, np.array(F)

    def _plan(self, err0, targets):
        # the vertical loop of PitchLite._plan with lists instead of arrays
        pl = super()._plan(err0, targets)
        k = len(self._sides)
        s_cols = [int(i) for i in self._s_idx]
        l_cols = [int(i) for i in self._l_idx]
        fr_all = pl.l_frames
        if fr_all is None and l_cols:
            fr_all = [self._l_frames(self._targets[None, self._l_idx] * 0 + pl.angles[None, self._l_idx], None)[0]] * self.substeps
        slipframes, svel = [], []
        for j in range(self.substeps):
            u = pl.u_pitch[j]
            if fr_all is not None:
                slipframes.append([(ga, gb, fx, fy, ux + u[l_cols[n_ // k]], uy)
                                   for n_, (ga, gb, fx, fy, ux, uy) in enumerate(fr_all[j])])
            else:
                slipframes.append(None)
            svel.append([(-u[s_cols[n_ // k]], 0.0) for n_ in range(len(s_cols) * k)])
        pl.slipframes, pl.svel = slipframes, svel
        return pl

    def _run_plan(self, plan):
        dt = self._dt
        stepped = False
        setv = _cp.cpBodySetVelocity
        sg = self._sg_ptrs
        assert self.mirror  # body angle is 0 on the rail: body-frame velocities are world ones
        last_sv = None
        for j, drive in enumerate(plan.drive):
            if not drive and not plan.slip_drive[j] and not self._body_moving():
                continue
            stepped = True
            self._apply_caps(plan.caps[j])
            fr = plan.slipframes[j]
            if fr is not None:
                self._place_l_feet(fr)
            sv = plan.svel[j]
            if sv != last_sv:
                for ptr, v in zip(sg, sv):
                    setv(ptr, v)
                last_sv = sv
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
