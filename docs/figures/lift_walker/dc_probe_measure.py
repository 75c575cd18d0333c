# Issue 14 (docs/lift_walker.md, "The damped walker with a camera and pushes"): the head speed
# damper's measure against the camera point's true world speed in a walk.
# Use: .venv/bin/python docs/figures/lift_walker/dc_probe_measure.py SCENARIO KZ DURATION_S
"""The shipped damper's measure (filtered, held) against the camera point's true world speed."""
import numpy as np, sys
from systems import controller_parts as cp
from diagrams.scenario import load_scenario_from_string
from diagrams.simulate import simulate_walk
base, kz, dur = sys.argv[1], sys.argv[2], float(sys.argv[3])
rec = []
orig = cp.HeadSpeedDamping.add_to
def add_to(self, u, tick, *, speed):
    V = tick.velocity(self._head_body)
    p = tick.pose(self._head_body).rotation().multiply(self._p_BC)
    true = float(V.translational()[0] + np.cross(V.rotational(), p)[0])
    rec.append((tick.t, self.measure_holds(tick), true, self.camera_speed(tick), speed))
    return orig(self, u, tick, speed=speed)
cp.HeadSpeedDamping.add_to = add_to
r = simulate_walk(load_scenario_from_string(f"base: {base}\ncontroller: {{kp: [20.0, 290.0, {kz}]}}\n"), dur)
a = np.array(rec, dtype=float); t, flat, true, raw, filt = a.T
k = t > 2.0
rms = lambda x: float(np.sqrt(np.mean(x ** 2)))
print(f"{base} Kz {kz} {dur} s fell={r.summary['fell']}: support foot flat {flat[k].mean():.0%} of ticks; "
      f"raw - true rms {rms((raw-true)[k]):.3f} m/s (flat ticks {rms((raw-true)[k & (flat>0)]):.3f}, others {rms((raw-true)[k & (flat==0)]):.3f}); "
      f"filtered - true rms {rms((filt-true)[k]):.3f}, mean {np.mean((filt-true)[k]):+.3f} m/s; true mean {true[k].mean():.3f}, filtered mean {filt[k].mean():.3f}; "
      f"mean force {np.mean(-200*(filt[k]-0.597)):.1f} N (with the true speed {np.mean(-200*(true[k]-0.597)):.1f} N)")
