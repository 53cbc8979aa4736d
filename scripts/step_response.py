"""Step responses, simulator vs ArduCopter SITL (issue 12, simulator fidelity; docs/simulator.md).

  step_response.py analyze FILE.csv        rise time, overshoot, lag of the two steps in FILE.csv
  step_response.py sitl OUT.csv [smoothed|quantized]
                                           fly the steps on a running SITL ($SITL_ADDRESS or
                                           tcp:127.0.0.1:5760, the ExternalNav defaults of
                                           crates/fls/tests/fixtures/sitl/), sending SIM_STATE's
                                           smoothed (default) or quantized position as ODOMETRY
                                           (sitl_link.py), write OUT.csv (the smoothed true
                                           position), then analyze it
  step_response.py hover OUT.csv [SECONDS [smoothed|quantized]]
                                           hold 1 m on a running SITL for SECONDS (default 30),
                                           feeding as above; the smoothed and the quantized true
                                           position and the EKF's (LOCAL_POSITION_NED) to OUT.csv,
                                           then their spread
  step_response.py exact HOVER.csv LOG.BIN SITL's exact position (SIM2 in the DataFlash log SITL
                                           wrote in its folder, logs/NNNNNNNN.BIN) over that hover:
                                           its σ per axis (SITL's hover wander) and how far the
                                           smoothed and the quantized positions were from it

The steps (both sides): hover at 1 m; at t = 10 s a 0.5 m step east; at t = 20 s a 0.5 m step up;
position setpoints (velocity 0, yaw 0 commanded: type mask 2496) at 30 Hz; perfect localization
(SITL: its true pose from SIM_STATE sent back as ODOMETRY). CSV columns: t_s,north_m,east_m,up_m,
true position. The simulator's side: `cargo run --release -p fls-sim --example 04_step_response`.
"""
import csv, sys, time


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


def sitl(path, feed="smoothed"):
    from sitl_link import SitlLink
    link = SitlLink(odometry_hz=120, smooth={"quantized": False, "smoothed": True}[feed])
    log, t0 = [], [None]
    # Measured on the smoothed true position whatever is fed (SIM_STATE's own steps are 1 cm).
    link.on_truth = lambda p: t0[0] is not None and log.append(
        (time.time() - t0[0], link.smoothed[0], link.smoothed[1], -link.smoothed[2]))
    link.start()
    t0[0] = time.time() - 6.0
    while time.time() - t0[0] < 30.0:
        t = time.time() - t0[0]
        link.target(2496, (0.0, 0.5 if t >= 10 else 0.0, -1.5 if t >= 20 else -1.0))
        link.pump(1 / 30)
    link.land(wait_s=8)
    with open(path, "w") as f:
        f.write("t_s,north_m,east_m,up_m\n")
        for t, n, e, u in log:
            if t >= 8.0:
                f.write(f"{t:.4f},{n:.5f},{e:.5f},{u:.5f}\n")
    analyze(path)


def spread(path):
    """Per axis of a hover log: the true position's σ and peak to peak, and the EKF estimate's error."""
    rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(path))]
    for axis in ("north", "east", "up"):
        x = [r[f"{axis}_m"] for r in rows]
        err = [r[f"ekf_{axis}_m"] - r[f"{axis}_m"] for r in rows if r[f"ekf_{axis}_m"] == r[f"ekf_{axis}_m"]]
        mean = sum(x) / len(x)
        sd = (sum((v - mean) ** 2 for v in x) / len(x)) ** 0.5
        emean = sum(err) / max(1, len(err))
        esd = (sum((v - emean) ** 2 for v in err) / max(1, len(err))) ** 0.5
        print(f"{path}: {axis}: true σ {sd * 1e3:.1f} mm, peak to peak {(max(x) - min(x)) * 1e3:.1f} mm; "
              f"EKF − true {emean * 1e3:+.1f} ± {esd * 1e3:.1f} mm")


def hover(path, seconds="30", feed="smoothed"):
    from sitl_link import SitlLink
    link = SitlLink(odometry_hz=120, smooth={"quantized": False, "smoothed": True}[feed])
    link.m.mav.command_long_send(1, 1, 511, 0, 32, 1e6 / 50, 0, 0, 0, 0, 0)
    ekf = [float("nan")] * 3
    handle = link._handle

    def with_estimate(msg):
        if msg.get_type() == "LOCAL_POSITION_NED":
            ekf[:] = [msg.x, msg.y, msg.z]
        handle(msg)
    link._handle = with_estimate
    log, t0 = [], [None]
    link.on_truth = lambda p: t0[0] is not None and log.append(
        (time.time() - t0[0], *link.smoothed, *ekf, *link.quantized[:2]))
    link.start()
    # LOCAL_POSITION_NED is relative to the EKF origin, the truth to the start: the mean of their
    # difference is the offset of the two frames, its σ the estimate's error (spread()).
    t0[0] = time.time()
    while time.time() - t0[0] < float(seconds) + 4.0:
        link.target(2496, (0.0, 0.0, -1.0))
        link.pump(1 / 30)
    link.land(wait_s=8)
    with open(path, "w") as f:
        f.write("t_s,north_m,east_m,up_m,ekf_north_m,ekf_east_m,ekf_up_m,quantized_north_m,quantized_east_m\n")
        for t, n, e, d, en, ee, ed, qn, qe in log:
            if 4.0 <= t <= float(seconds) + 4.0:
                f.write(f"{t:.4f},{n:.5f},{e:.5f},{-d:.5f},{en:.5f},{ee:.5f},{-ed:.5f},{qn:.5f},{qe:.5f}\n")
    spread(path)


def exact(hover_csv, log_bin):
    """SIM2 over a hover log: put on the log's clock by the shift that best matches the smoothed
    path (0.5 s grid over the whole log, then 2 ms), then σ per axis and the others' error."""
    import bisect
    from pymavlink import mavutil
    log = mavutil.mavlink_connection(log_bin)
    t, ne = [], []
    while (m := log.recv_match(type="SIM2")) is not None:
        t.append(m.TimeUS * 1e-6)
        ne.append((m.PN, m.PE))
    rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(hover_csv))]

    def at(time_s, axis):
        i = bisect.bisect_left(t, time_s)
        if i <= 0 or i >= len(t):
            return None
        w = (time_s - t[i - 1]) / (t[i] - t[i - 1])
        return ne[i - 1][axis] * (1 - w) + ne[i][axis] * w

    def cost(shift):
        d = [(r["north_m"] - x) ** 2 for r in rows[::5] if (x := at(r["t_s"] + shift, 0)) is not None]
        return (sum(d) / len(d)) ** 0.5 if len(d) > 50 else float("inf")
    shift = min((x * 0.5 for x in range(int(t[-1] * 2))), key=cost)
    shift = min((shift + x * 0.002 for x in range(-500, 500)), key=cost)
    for axis, name in ((0, "north"), (1, "east")):
        pairs = [(x, r) for r in rows if (x := at(r["t_s"] + shift, axis)) is not None]
        x = [p[0] for p in pairs]
        sd = lambda v: (sum((a - sum(v) / len(v)) ** 2 for a in v) / len(v)) ** 0.5
        print(f"{hover_csv}: {name}: SIM2 σ {sd(x) * 1e3:.1f} mm; smoothed − SIM2 "
              f"±{sd([r[f'{name}_m'] - a for a, r in pairs]) * 1e3:.1f} mm, quantized − SIM2 "
              f"±{sd([r[f'quantized_{name}_m'] - a for a, r in pairs]) * 1e3:.1f} mm (SIM2 read {shift:.3f} s later)")


if __name__ == "__main__":
    {"analyze": analyze, "sitl": sitl, "hover": hover, "spread": spread, "exact": exact}[sys.argv[1]](*sys.argv[2:])
