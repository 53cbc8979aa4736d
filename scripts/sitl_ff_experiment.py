"""Issue 12 experiment on real firmware: does acceleration feed-forward reduce Δ_Traj on ArduCopter?

Flies a trajectory (`fls illuminate`'s trajectory.json, reference format) on a running ArduCopter
SITL (tcp:127.0.0.1:5760, ExternalNav defaults of crates/fls/tests/fixtures/sitl/extnav.parm) three
passes, sending SET_POSITION_TARGET_LOCAL_NED with position + velocity (type mask 3520) or position
+ velocity + acceleration (3072; the acceleration is the gradient of the planned velocities), with
ExternalNav ODOMETRY taken from SITL's true pose (SIM_STATE) on the same link. Prints Δ_Traj of the
true path over the passes (centroid-aligned, nearest setpoint, RMS; DESIGN §6). Start SITL fresh for
each run (it exits when this client disconnects). Results: docs/notes/sitl.md.

usage: sitl_ff_experiment.py TRAJECTORY.json ff|noff
"""
import json, math, sys, time
import numpy as np
traj = json.load(open(sys.argv[1])); use_ff = sys.argv[2] == "ff"; passes = 3
fps = traj["fps"]; tau = 1 / fps
P, V = [], []
for seg in traj["segments"]:
    P += seg["position"]
    V += seg["velocity"]
# letter (x right, y depth, z up) -> NED (n = y, e = x, d = -(1 + z))
def ned(p): return np.array([p[1], p[0], -(1.0 + p[2])])
def nedv(v): return np.array([v[1], v[0], -v[2]])
Pn = np.array([ned(p) for p in P]); Vn = np.array([nedv(v) for v in V])
An = np.gradient(Vn, tau, axis=0)
from sitl_link import SitlLink
link = SitlLink()
log, rec = [], [False]
link.on_truth = lambda p: rec[0] and log.append(np.array(p))
def target(p, v=None, a=None):
    """Yaw ignored: position (3576), + velocity (3520), + acceleration (3072)."""
    mask = 3072 if a is not None else 3520 if v is not None else 3576
    link.target(mask, p, np.zeros(3) if v is None else v, np.zeros(3) if a is None else a)
link.start()
# approach
start = Pn[0]; here = np.array(link.truth)
for k in range(1, 91):
    s = k / 90; w = 3 * s * s - 2 * s ** 3; target(here + (start - here) * w); link.pump(tau)
for _ in range(30): target(start); link.pump(tau)
rec[0] = True; t0 = time.time()
for p in range(passes):
    for k in range(len(Pn)):
        due = t0 + (p * len(Pn) + k + 1) * tau
        target(Pn[k], Vn[k], An[k] if use_ff else None)
        link.pump(max(0.0, due - time.time()))
rec[0] = False
target(Pn[-1]); link.pump(1)
link.land()
flown = np.array(log); plan = Pn
fc = flown - flown.mean(0); pc = plan - plan.mean(0)
d = np.sqrt(((fc[:, None, :] - pc[None, :, :]) ** 2).sum(-1)).min(1)
print(f"{sys.argv[1].split('/')[-1]} ff={use_ff}: Δ_Traj {1000 * math.sqrt((d ** 2).mean()):.1f} mm over {len(flown)} samples, landed={not link.armed}")
