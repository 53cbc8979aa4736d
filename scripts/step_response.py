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


def sitl(path):
    from sitl_link import SitlLink
    link = SitlLink(odometry_hz=120)
    log, t0 = [], [None]
    link.on_truth = lambda p: t0[0] is not None and log.append((time.time() - t0[0], p[0], p[1], -p[2]))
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


if __name__ == "__main__":
    {"analyze": analyze, "sitl": sitl}[sys.argv[1]](sys.argv[2])
