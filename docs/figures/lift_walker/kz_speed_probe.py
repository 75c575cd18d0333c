"""Per-step diagnosis of a logged walk: what the head-lift term does at the support leg.

Usage: .venv/bin/python docs/figures/lift_walker/kz_speed_probe.py SCENARIO_FILE WALK_DIR [SKIP_S]

Reads WALK_DIR/walk.npz (vls-walk's arrays) and rebuilds the scenario's
diagram (no simulation) to evaluate, at every logged state, the support-rooted
head Jacobian J_h of eq. 31 and split the head-lift torque J_h^T Kp dpsi into
its three terms (Kpitch dpitch, Kx dx, Kz dz) at the support ankle, knee and
hip. Prints per-step means (steps whose exchange is after SKIP_S, default 3 s)
and their averages. The torques are recomputed from the logged state and the
logged dpsi, so they are the law's (before the sole clip and the other parts).
"""

from __future__ import annotations

import sys

import numpy as np

from diagrams.scenario import load_scenario
from diagrams.walking import build_walking_diagram
from systems.vls_law import PAPER_PATTERN


def main(scenario_file, walk_dir, skip_s=3.0):
    scenario = load_scenario(scenario_file)
    diagram, h = build_walking_diagram(scenario)
    plant = h.plant
    law = h.controller._law
    ctx = plant.CreateDefaultContext()
    d = np.load(f"{walk_dir}/walk.npz", allow_pickle=True)
    t, x, gv, e = d["t"], d["state"], d["gait_vector"], d["head_error"]
    act = d["net_actuation"]
    names = [str(n) for n in d["actuator_names"]]
    waist, neck = d["waist_W"], d["neck_W"]
    feet = {"left": d["left_foot_W"], "right": d["right_foot_W"]}
    left = gv[:, 1] > 0.5
    exch = gv[:, 3]
    pivot = gv[:, 4] > 0.5
    idx = np.flatnonzero(np.diff(exch) != 0) + 1
    kp = np.asarray(law.kp, float)
    # Every logged sample (the state logger's period, 3 ms), or a subsample of about 4000.
    rows = {f"{s}_{j}": names.index(f"{s}_{j}") for s in ("left", "right")
            for j in ("ankle", "knee", "hip")}
    nt = len(t)
    sel = np.arange(0, nt, max(1, nt // 4000))
    terms = np.full((nt, 3, 3), np.nan)  # [sample, joint (ankle, knee, hip), term (pitch, x, z)]
    net = np.full((nt, 3), np.nan)
    # Power of each lift term on all actuated joints, and of the net actuation [W].
    nq = plant.num_positions()
    inst = h.humanoid.model_instance
    vcol = np.array([nq + plant.get_joint_actuator(a).joint().velocity_start()
                     for a in plant.GetJointActuatorIndices(inst)])
    power = np.full((nt, 3), np.nan)
    power_net = np.full((nt, 4), np.nan)  # all joints, support ankle, support knee, support hip
    for i in sel:
        support = "left" if left[i] else "right"
        plant.SetPositionsAndVelocities(ctx, x[i])  # walk.npz's state is the plant's [q; v]
        chain = h.support_rooted.Calc(ctx, support, bool(pivot[i]), x=x[i])
        J = chain.jacobian(law.head_frame, law.p_BC, rows=PAPER_PATTERN)
        for k in range(3):
            f = np.zeros(3)
            f[k] = kp[k] * e[i, k]
            u = chain.actuation_from_chain(J.T @ f)
            power[i, k] = float(u @ x[i, vcol])
            for jj, j in enumerate(("ankle", "knee", "hip")):
                terms[i, jj, k] = u[rows[f"{support}_{j}"]]
        for jj, j in enumerate(("ankle", "knee", "hip")):
            net[i, jj] = act[i, rows[f"{support}_{j}"]]
        qd = x[i, vcol]
        power_net[i, 0] = float(act[i] @ qd)
        for jj, j in enumerate(("ankle", "knee", "hip")):
            r = rows[f"{support}_{j}"]
            power_net[i, 1 + jj] = act[i, r] * qd[r]
    out = []
    for a, b in zip(idx[:-1], idx[1:]):
        if t[a] < skip_s:
            continue
        support = "left" if left[a] else "right"
        swing = "right" if support == "left" else "left"
        s = slice(a, b)
        def m(arr):
            return float(np.nanmean(arr[s]))
        dur = t[b] - t[a]
        step = feet[swing][b, 0] - feet[support][a, 0]  # new support foot minus old
        v = (waist[b - 1, 0] - waist[a, 0]) / (t[b - 1] - t[a])
        land = feet[swing][b, 0] - waist[b, 0]
        head_ahead = m(neck[:, 0] - feet[support][:, 0])
        tm = np.nanmean(terms[s], axis=0)
        out.append(dict(t=t[a], dur=dur, step=step, v=v, land=land, head_ahead=head_ahead,
                        dpitch=m(e[:, 0]), dx=m(e[:, 1]), dz=m(e[:, 2]),
                        ank=tm[0], knee=tm[1], hip=tm[2], net=np.nanmean(net[s], axis=0),
                        pivot=float(np.mean(pivot[s])), waist_z=m(waist[:, 2]),
                        work=np.trapezoid(power[s], t[s], axis=0),
                        work_pivot=np.trapezoid(np.where(pivot[s, None], power[s], 0.0), t[s], axis=0),
                        work_net=np.trapezoid(power_net[s], t[s], axis=0),
                        v_start=(waist[a + 20, 0] - waist[a, 0]) / (t[a + 20] - t[a]),
                        ))
    print(f"# {scenario_file}: kp {kp}, {len(out)} steps after {skip_s} s")
    hdr = ("t dur step v land head-sup dpitch dx dz | ankle: pitch x z net | knee: pitch x z net"
           " | hip: pitch x z net | pivot waist_z")
    print(hdr)
    for r in out:
        print(f"{r['t']:.2f} {r['dur']:.3f} {r['step']:.3f} {r['v']:.3f} {r['land']:.3f} "
              f"{r['head_ahead']:.3f} {r['dpitch']:.3f} {r['dx']:.3f} {r['dz']:.3f} | "
              + " | ".join(" ".join(f"{r[j][k]:7.1f}" for k in range(3)) + f" {r['net'][jj]:7.1f}"
                           for jj, j in enumerate(("ank", "knee", "hip")))
              + f" | {r['pivot']:.2f} {r['waist_z']:.3f}")
    keys = ("dur", "step", "v", "land", "head_ahead", "dpitch", "dx", "dz", "pivot", "waist_z")
    print("MEAN " + " ".join(f"{k}={np.mean([r[k] for r in out]):.4f}" for k in keys))
    for jj, j in enumerate(("ank", "knee", "hip")):
        tm = np.mean([r[j] for r in out], axis=0)
        nm = np.mean([r["net"][jj] for r in out])
        print(f"MEAN {j}: pitch {tm[0]:.1f} x {tm[1]:.1f} z {tm[2]:.1f} sum {tm.sum():.1f} net {nm:.1f} N m")
    w = np.mean([r["work"] for r in out], axis=0)
    wn = np.mean([r["work_net"] for r in out], axis=0)
    wp = np.mean([r["work_pivot"] for r in out], axis=0)
    print(f"MEAN work per step while the support heel is up [J]: pitch {wp[0]:.1f} x {wp[1]:.1f} z {wp[2]:.1f}")
    print(f"MEAN work per step [J]: lift terms pitch {w[0]:.1f} x {w[1]:.1f} z {w[2]:.1f}; "
          f"net actuation all {wn[0]:.1f}, support ankle {wn[1]:.1f} knee {wn[2]:.1f} hip {wn[3]:.1f}")
    # Per-phase power of the Kz term and of the net actuation at the support ankle, knee, hip [W],
    # and the support knee's rate [rad/s].
    kz_pow = np.full((nt, 3), np.nan)
    net_pow = np.full((nt, 3), np.nan)
    knee_rate = np.full(nt, np.nan)
    for i in sel:
        support = "left" if left[i] else "right"
        for jj, j in enumerate(("ankle", "knee", "hip")):
            r = rows[f"{support}_{j}"]
            kz_pow[i, jj] = terms[i, jj, 2] * x[i, vcol[r]]
            net_pow[i, jj] = act[i, r] * x[i, vcol[r]]
        knee_rate[i] = x[i, vcol[rows[f"{support}_knee"]]]
    print("phase: Kz-term power ankle knee hip | net power ankle knee hip | knee rate | work by phase [J]: Kz knee, net knee")
    for q in range(5):
        acc = []
        for a, b in zip(idx[:-1], idx[1:]):
            if t[a] < skip_s:
                continue
            ph = (np.arange(a, b) - a) / (b - a)
            ii = np.arange(a, b)[(ph >= q / 5) & (ph < (q + 1) / 5)]
            acc.append(np.r_[np.nanmean(kz_pow[ii], axis=0), np.nanmean(net_pow[ii], axis=0),
                             np.nanmean(knee_rate[ii]),
                             np.trapezoid(kz_pow[ii, 1], t[ii]), np.trapezoid(net_pow[ii, 1], t[ii])])
        print(f"  {q / 5:.1f}-{(q + 1) / 5:.1f}: " + " ".join(f"{v:8.2f}" for v in np.mean(acc, axis=0)))
    # The support knee's flexion over the step (the plant's knee angle, per fifth) and the waist's bob.
    snames = [str(n) for n in d["state_names"]]
    kq = {sd: snames.index(f"{sd}_knee_q") for sd in ("left", "right")}
    acc = []
    for a, b in zip(idx[:-1], idx[1:]):
        if t[a] < skip_s:
            continue
        support = "left" if left[a] else "right"
        ph = (np.arange(a, b) - a) / (b - a)
        k = x[a:b, kq[support]]
        acc.append([k[0]] + [k[(ph >= q / 5) & (ph < (q + 1) / 5)].mean() for q in range(5)]
                   + [k.min(), waist[a, 2], waist[a:b, 2].min(), waist[a:b, 2].max()])
    print("support knee [rad]: at the exchange, per fifth, min | waist z [m]: at the exchange, min, max")
    print("  " + " ".join(f"{v:.3f}" for v in np.mean(acc, axis=0)))
    # Within-step profile: the lift terms at the ankle in 5 phase bins.
    print("phase bins (0-1 of the step): ankle Kx / Kz term, dx, dz, head-sup, waist vx, net ankle, pivot, net ankle power, Kx power, Kz power")
    bins = np.zeros((5, 11))
    n = 0
    for a, b in zip(idx[:-1], idx[1:]):
        if t[a] < skip_s:
            continue
        support = "left" if left[a] else "right"
        ph = (np.arange(a, b) - a) / (b - a)
        vx = np.gradient(waist[a:b, 0], t[a:b])
        for q in range(5):
            mk = (ph >= q / 5) & (ph < (q + 1) / 5)
            ii = np.arange(a, b)[mk]
            bins[q] += [np.nanmean(terms[ii, 0, 1]), np.nanmean(terms[ii, 0, 2]),
                        np.mean(e[ii, 1]), np.mean(e[ii, 2]),
                        np.mean(neck[ii, 0] - feet[support][ii, 0]), np.mean(vx[mk]),
                        np.nanmean(net[ii, 0]), np.mean(pivot[ii]), np.nanmean(power_net[ii, 1]),
                        np.nanmean(power[ii, 1]), np.nanmean(power[ii, 2])]
        n += 1
    for q in range(5):
        print(f"  {q / 5:.1f}-{(q + 1) / 5:.1f}: " + " ".join(f"{v:8.3f}" for v in bins[q] / n))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], *(float(a) for a in sys.argv[3:]))
