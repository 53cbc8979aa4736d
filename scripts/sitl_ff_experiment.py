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
from pymavlink import mavutil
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
HOME = (34.0205, -118.2856)
m = mavutil.mavlink_connection('tcp:127.0.0.1:5760', source_system=1, source_component=191)
m.wait_heartbeat(timeout=30)
for mid, hz in [(108, 100), (193, 5), (33, 5), (49, 1)]:
    m.mav.command_long_send(1, 1, 511, 0, mid, 1e6 / hz, 0, 0, 0, 0, 0)
state = {"truth": None, "alt0": None, "flags": 0, "lat": 0, "armed": False, "log": [], "rec": False}
def pump(dt):
    end = time.time() + dt
    while True:
        msg = m.recv_match(blocking=True, timeout=max(0.0, min(0.005, end - time.time())))
        if msg:
            t = msg.get_type()
            if t == "SIM_STATE":
                lat, lon, alt = msg.lat_int * 1e-7, msg.lon_int * 1e-7, msg.alt
                if state["alt0"] is None: state["alt0"] = alt
                n = math.radians(lat - HOME[0]) * 6378137; e = math.radians(lon - HOME[1]) * 6378137 * math.cos(math.radians(HOME[0]))
                state["truth"] = np.array([n, e, -(alt - state["alt0"])])
                if state["rec"]: state["log"].append(state["truth"].copy())
                q = [1, 0, 0, 0]
                m.mav.odometry_send(int(time.time() * 1e6) & 0xFFFFFFFFFFFF, 20, 12, *state["truth"], q, 0, 0, 0,
                                    float('nan'), float('nan'), float('nan'), [float('nan')] + [0] * 20, [float('nan')] + [0] * 20, 0, 0, 100)
            elif t == "EKF_STATUS_REPORT": state["flags"] = msg.flags
            elif t == "GLOBAL_POSITION_INT": state["lat"] = msg.lat
            elif t == "HEARTBEAT" and msg.get_srcComponent() == 1: state["armed"] = bool(msg.base_mode & 128)
        if time.time() >= end: return
def target(p, v=None, a=None):
    """A GUIDED target in LOCAL_NED, yaw ignored: position (3576), + velocity (3520), + acceleration (3072)."""
    mask = 3072 if a is not None else 3520 if v is not None else 3576
    v = np.zeros(3) if v is None else v
    a = np.zeros(3) if a is None else a
    m.mav.set_position_target_local_ned_send(0, 1, 1, 1, mask, *p, *v, *a, 0, 0)
# EKF: initialised, origin until confirmed, location
while not (state["flags"] and not state["flags"] & 1024): pump(0.1)
while state["lat"] == 0:
    m.mav.set_gps_global_origin_send(1, int(HOME[0] * 1e7), int(HOME[1] * 1e7), 70000, 0); pump(0.5)
while not (state["flags"] & 0x3f == 0x3f): pump(0.1)
m.mav.command_long_send(1, 1, 176, 0, 1, 4, 0, 0, 0, 0, 0); pump(0.5)
for _ in range(30):
    m.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0); pump(1.0)
    if state["armed"]: break
m.mav.command_long_send(1, 1, 22, 0, 0, 0, 0, 0, 0, 0, 1.0); pump(6)
# approach
start = Pn[0]; here = state["truth"].copy()
for k in range(1, 91):
    s = k / 90; w = 3 * s * s - 2 * s ** 3; target(here + (start - here) * w); pump(tau)
for _ in range(30): target(start); pump(tau)
state["rec"] = True; t0 = time.time()
for p in range(passes):
    for k in range(len(Pn)):
        due = t0 + (p * len(Pn) + k + 1) * tau
        target(Pn[k], Vn[k], An[k] if use_ff else None)
        pump(max(0.0, due - time.time()))
state["rec"] = False
target(Pn[-1]); pump(1)
m.mav.command_long_send(1, 1, 21, 0, 0, 0, 0, 0, 0, 0, 0)
for _ in range(20):
    pump(1)
    if not state["armed"]: break
flown = np.array(state["log"]); plan = Pn
fc = flown - flown.mean(0); pc = plan - plan.mean(0)
d = np.sqrt(((fc[:, None, :] - pc[None, :, :]) ** 2).sum(-1)).min(1)
print(f"{sys.argv[1].split('/')[-1]} ff={use_ff}: Δ_Traj {1000 * math.sqrt((d ** 2).mean()):.1f} mm over {len(flown)} samples, landed={not state['armed']}")
