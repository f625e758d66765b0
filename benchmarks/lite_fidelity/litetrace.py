"""Lite model with per-sub-step records (loads, caps, body x, drive)."""
import math
import numpy as np
from multiped_lite.sim import lite as L
from multiped_lite.sim.lite import LiteSimulator, _cp


def make_recording(base=LiteSimulator):
    class Rec(base):
        record = None  # list when recording

        def _share_loads(self, px, depth, g0, g1, normal):
            out = super()._share_loads(px, depth, g0, g1, normal)
            self._last_loads = out
            self._last_normal = np.asarray(normal)
            self._last_depth = depth; self._last_px = px; self._last_g = (g0, g1)
            return out

        def step(self, levels):
            if self.record is None:
                return super().step(levels)
            self._plans.clear()
            levels = np.asarray(levels, dtype=int)
            targets = self.level_table[self._mod_range, levels]
            err0 = targets - self._angles
            err0[np.abs(err0) < L.SNAP_RAD] = 0.0
            self._targets = targets
            plan = self._plan(err0, targets)
            loads = getattr(plan, "sub_loads", None)
            if loads is None:
                loads = self._last_loads
            sub_th = getattr(plan, "sub_th", None)
            normal = self._last_normal
            sign = np.sign(err0)[None, :]
            ref = targets[None, :] - sign * L.servo_error(err0[None, :], self._nref[:, None], self._max_step)
            frames = plan.l_frames
            dt = self._dt
            for j, drive in enumerate(plan.drive):
                x0 = self._pose2()[0]
                if drive or self._body_moving():
                    self._apply_caps(plan.caps[j])
                    if frames is not None:
                        self._place_l_feet(frames[j])
                    _cp.cpSpaceStep(self._space_ptr, dt)
                x1 = self._pose2()[0]
                self.record.append(dict(j=j, x=x1, dx=x1 - x0, loads=loads[j].copy(), normal=0.0,
                                        angles=ref[j + 1].copy(), caps=list(plan.caps[j]), drive=drive, th=math.degrees(sub_th[j]) if sub_th else 0.0))
            if not self._body_moving():
                self.body.velocity, self.body.angular_velocity = (0.0, 0.0), 0.0
            self._apply_caps(plan.caps[-1])
            if plan.l_final is not None:
                self._place_l_feet(plan.l_final)
            self._reanchor(plan.s_tips)
            self._angles = plan.angles.copy()
            self._z, self._vz, self._g0, self._g1 = plan.z, plan.vz, plan.g0, plan.g1
            self._loads, self._depth, self._px = plan.loads, plan.depth, plan.px
            if hasattr(plan, "th"):
                self._th, self._w = plan.th, plan.w
            self._settled = plan.vz == 0.0 and not self._body_moving()
    return Rec
