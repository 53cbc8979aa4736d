"""Step responses, simulator vs ArduCopter SITL (issue 12, simulator fidelity; docs/simulator.md).

  step_response.py analyze FILE.csv        rise time, overshoot, lag of the two steps in FILE.csv
  step_response.py sitl OUT.csv            fly the steps on a running SITL (tcp:127.0.0.1:5760, the
                                           ExternalNav defaults of crates/fls/tests/fixtures/sitl/),
                                           write OUT.csv, then analyze it

The steps (both sides): hover at 1 m; at t = 10 s a 0.5 m step east; at t = 20 s a 0.5 m step up;
position setpoints (velocity 0, yaw 0 commanded: type mask 2496) at 30 Hz; perfect localization
(SITL: its true pose from SIM_STATE sent back as ODOMETRY). CSV columns: t_s,north_m,east_m,up_m,
true position. The simulator's side: `cargo run --release -p fls-sim --example 04_step_response`.
"""
import csv, math, sys, time


def analyze(path):
    rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(path))]
    out = []
    for name, key, t0, t1 in (("0.5 m east", "east_m", 10.0, 20.0), ("0.5 m up", "up_m", 20.0, 30.0)):
        seg = [(r["t_s"] - t0, r[key]) for r in rows if t0 - 0.5 <= r["t_s"] < t1]
        start = sum(x for t, x in seg if t < 0) / max(1, sum(1 for t, _ in seg if t < 0))
        step = 0.5
        y = [(t, (x - start) / step) for t, x in seg if t >= 0]
        def first(level):
            return next((t for t, v in y if v >= level), float("nan"))
        t10, t50, t90 = first(0.1), first(0.5), first(0.9)
        peak = max(v for _, v in y)
        # settled: last time outside ±2 % of the step
        outside = [t for t, v in y if abs(v - 1.0) > 0.02]
        settle = outside[-1] if outside else 0.0
        out.append((name, t90 - t10, (peak - 1.0) * 100, t50, settle))
        print(f"{path}: {name}: rise 10-90 % {t90 - t10:.2f} s, overshoot {(peak - 1) * 100:.1f} %, "
              f"50 % at {t50:.2f} s, settled (2 %) {settle:.2f} s")
    return out


def sitl(path):
    from pymavlink import mavutil
    HOME = (34.0205, -118.2856)
    m = mavutil.mavlink_connection("tcp:127.0.0.1:5760", source_system=1, source_component=191)
    m.wait_heartbeat(timeout=30)
    for mid, hz in [(108, 120), (193, 5), (33, 5), (49, 1)]:
        m.mav.command_long_send(1, 1, 511, 0, mid, 1e6 / hz, 0, 0, 0, 0, 0)
    st = {"truth": None, "alt0": None, "flags": 0, "lat": 0, "log": [], "t0": None}
    def pump(dt):
        end = time.time() + dt
        while True:
            msg = m.recv_match(blocking=True, timeout=max(0.0, min(0.005, end - time.time())))
            if msg:
                t = msg.get_type()
                if t == "SIM_STATE":
                    lat, lon, alt = msg.lat_int * 1e-7, msg.lon_int * 1e-7, msg.alt
                    if st["alt0"] is None:
                        st["alt0"] = alt
                    n = math.radians(lat - HOME[0]) * 6378137
                    e = math.radians(lon - HOME[1]) * 6378137 * math.cos(math.radians(HOME[0]))
                    st["truth"] = (n, e, -(alt - st["alt0"]))
                    if st["t0"] is not None:
                        st["log"].append((time.time() - st["t0"], n, e, alt - st["alt0"]))
                    m.mav.odometry_send(int(time.time() * 1e6) & 0xFFFFFFFFFFFF, 20, 12, *st["truth"], [1, 0, 0, 0],
                                        0, 0, 0, float("nan"), float("nan"), float("nan"),
                                        [float("nan")] + [0] * 20, [float("nan")] + [0] * 20, 0, 0, 100)
                elif t == "EKF_STATUS_REPORT":
                    st["flags"] = msg.flags
                elif t == "GLOBAL_POSITION_INT":
                    st["lat"] = msg.lat
            if time.time() >= end:
                return
    def target(n, e, d):
        m.mav.set_position_target_local_ned_send(0, 1, 1, 1, 2496, n, e, d, 0, 0, 0, 0, 0, 0, 0, 0)
    while not (st["flags"] and not st["flags"] & 1024):
        pump(0.1)
    while st["lat"] == 0:
        m.mav.set_gps_global_origin_send(1, int(HOME[0] * 1e7), int(HOME[1] * 1e7), 70000, int(time.time() * 1e6))
        pump(0.5)
    m.set_mode("GUIDED")
    for _ in range(60):
        m.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        pump(1.0)
        hb = m.messages.get("HEARTBEAT")
        if hb and hb.base_mode & 128:
            break
    m.mav.command_long_send(1, 1, 22, 0, 0, 0, 0, 0, 0, 0, 1.0)
    pump(6.0)
    st["t0"] = time.time() - 6.0
    while time.time() - st["t0"] < 30.0:
        t = time.time() - st["t0"]
        target(0.0, 0.5 if t >= 10 else 0.0, -1.5 if t >= 20 else -1.0)
        pump(1 / 30)
    m.mav.command_long_send(1, 1, 21, 0, 0, 0, 0, 0, 0, 0, 0)
    pump(8.0)
    with open(path, "w") as f:
        f.write("t_s,north_m,east_m,up_m\n")
        for t, n, e, u in st["log"]:
            if t >= 8.0:
                f.write(f"{t:.4f},{n:.5f},{e:.5f},{u:.5f}\n")
    analyze(path)


if __name__ == "__main__":
    {"analyze": analyze, "sitl": sitl}[sys.argv[1]](sys.argv[2])
