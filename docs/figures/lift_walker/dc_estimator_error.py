# Issue 14 (docs/lift_walker.md, "The damped walker with a camera and pushes"): the pose
# estimator's and the raw frame's error against the plant's true X_HR every 3 ms in a walk.
# Use: .venv/bin/python docs/figures/lift_walker/dc_estimator_error.py 'base: SCENARIO' DURATION_S
"""rms error of the estimate and the raw frame against the plant's true X_HR every 3 ms (after 2 s)."""
import sys
import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from diagrams.scenario import load_scenario_from_string
from diagrams.walking import build_walking_diagram
text, duration = sys.argv[1].replace("\\n", "\n"), float(sys.argv[2])
scenario = load_scenario_from_string(text)
diagram, handles = build_walking_diagram(scenario)
simulator = Simulator(diagram)
root = simulator.get_mutable_context()
handles.set_initial_state(root)
simulator.Initialize()
plant = handles.plant
pc = plant.GetMyContextFromRoot(root)
head = plant.GetBodyByName("head")
X_BH = RigidTransform(scenario.controller.camera_offset_m)
systems = {"sensor": handles.pose_sensor}
if "pose_estimator" in handles.extras:
    systems["estimator"] = handles.extras["pose_estimator"]
err = {k: [] for k in systems}
flat = []
t = 0.0
while t < duration - 1e-9:
    t = round(t + 0.003, 9)
    simulator.AdvanceTo(t)
    X_WH = plant.EvalBodyPoseInWorld(pc, head).multiply(X_BH)
    truth = X_WH.InvertAndCompose(plant.EvalBodyPoseInWorld(pc, handles.target_body))
    for k, s in systems.items():
        est = RigidTransform(s.GetOutputPort("X_HR").Eval(s.GetMyContextFromRoot(root)))
        d = truth.InvertAndCompose(est)
        err[k].append((np.linalg.norm(est.translation() - truth.translation()),
                       abs(d.rotation().ToAngleAxis().angle())))
    rep = handles.gait_state.GetOutputPort("gait_report").Eval(handles.gait_state.GetMyContextFromRoot(root))
    flat.append(rep.evidence[rep.support_side].flat)
    if rep.exchange_count > 0 and plant.EvalBodyPoseInWorld(pc, head).translation()[2] < 1.0:
        print("fell at", t); break
flat = np.array(flat)
n = len(flat); keep = np.arange(n) * 0.003 > 2.0
settled = np.array([flat[max(0, i - 12):i + 1].all() for i in range(n)])
for k, e in err.items():
    e = np.array(e); rms = lambda x: float(np.sqrt(np.mean(x ** 2)))
    print(f"{k}: rms position {1e3*rms(e[keep,0]):.1f} mm, angle {1e3*rms(e[keep,1]):.2f} mrad; "
          f"support flat since the frame: {1e3*rms(e[keep & settled,0]):.1f} mm, {1e3*rms(e[keep & settled,1]):.2f} mrad "
          f"({(keep & settled).sum() / keep.sum():.0%} of samples)")
