"""A pymavlink link to a running ArduCopter SITL flown the way `fls fly` flies it (ExternalNav with SITL's
true pose as ODOMETRY), shared by the SITL experiment scripts (sitl_ff_experiment.py, step_response.py).

  link = SitlLink()            # $SITL_ADDRESS or tcp:127.0.0.1:5760, streams requested
  link.start(record=None)      # EKF initialised, origin until confirmed, location, GUIDED, arm, take off 1 m
  link.pump(dt)                # receive for dt s, answering each SIM_STATE with ODOMETRY
  link.truth                   # NED true position, m (from SIM_STATE, relative to the start)
  link.on_truth = fn           # called with each new true position (recording)
"""
import math, os, time

HOME = (34.0205, -118.2856)
EARTH_RADIUS_M = 6378137


class SitlLink:
    def __init__(self, address=None, odometry_hz=100, smooth=False):
        from pymavlink import mavutil
        address = address or os.environ.get("SITL_ADDRESS", "tcp:127.0.0.1:5760")
        self.m = mavutil.mavlink_connection(address, source_system=1, source_component=191)
        self.m.wait_heartbeat(timeout=30)
        for mid, hz in [(108, odometry_hz), (193, 5), (33, 5), (49, 1)]:
            self.m.mav.command_long_send(1, 1, 511, 0, mid, 1e6 / hz, 0, 0, 0, 0, 0)
        self.truth, self.alt0, self.flags, self.lat, self.armed = None, None, 0, 0, False
        self.on_truth = None
        # SIM_STATE's position is SITL's own Location: latitude and longitude in 1e-7 degrees,
        # altitude in centimetres: steps of 11.1 mm north, 9.2 mm east here and 10 mm up.
        # `smoothed` is SIM_STATE's velocity integrated and pulled towards that position with a
        # 2 s time constant (a complementary filter). `truth` (sent back as ODOMETRY) is
        # `smoothed` with smooth=True, else the quantized position. SITL truncates the steps
        # towards zero from an origin it moves to the vehicle once a second, so a moving position
        # trails by half a step: before the filter, north and east are moved half a step along
        # the last second's net displacement (in proportion below half a step), as the Rust
        # stand-in in crates/fls/tests/sitl.rs does (`Smoother`).
        self.smooth, self.quantized, self.smoothed, self._last = smooth, None, None, None
        self._recent = []  # (time, vn, ve) over the last second

    def pump(self, dt):
        end = time.time() + dt
        while True:
            msg = self.m.recv_match(blocking=True, timeout=max(0.0, min(0.005, end - time.time())))
            if msg:
                self._handle(msg)
            if time.time() >= end:
                return

    def _handle(self, msg):
        t = msg.get_type()
        if t == "SIM_STATE":
            lat, lon, alt = msg.lat_int * 1e-7, msg.lon_int * 1e-7, msg.alt
            if self.alt0 is None:
                self.alt0 = alt
            n = math.radians(lat - HOME[0]) * EARTH_RADIUS_M
            e = math.radians(lon - HOME[1]) * EARTH_RADIUS_M * math.cos(math.radians(HOME[0]))
            self.quantized = (n, e, -(alt - self.alt0))
            now = time.time()
            v = (msg.vn, msg.ve, msg.vd)
            self._recent = [r for r in self._recent if r[0] >= now - 1.0] + [(now, msg.vn, msg.ve)]
            moved = [sum(0.5 * (a[i] + b[i]) * (b[0] - a[0]) for a, b in zip(self._recent, self._recent[1:]))
                     for i in (1, 2)]
            step_n = math.radians(1e-7) * EARTH_RADIUS_M
            steps = (step_n, step_n * math.cos(math.radians(HOME[0])))
            shifted = [q + 0.5 * st * max(-1.0, min(1.0, d / (0.5 * st)))
                       for q, st, d in zip(self.quantized[:2], steps, moved)] + [self.quantized[2]]
            if self.smoothed is None:
                self.smoothed = tuple(shifted)
            else:
                t_last, v_last = self._last
                dt = min(0.1, now - t_last)
                k = min(1.0, dt / 2.0)
                predicted = [p + 0.5 * (a + b) * dt for p, a, b in zip(self.smoothed, v_last, v)]
                self.smoothed = tuple(p + k * (q - p) for p, q in zip(predicted, shifted))
            self._last = (now, v)
            self.truth = self.smoothed if self.smooth else self.quantized
            if self.on_truth:
                self.on_truth(self.truth)
            nan = float("nan")
            self.m.mav.odometry_send(int(time.time() * 1e6) & 0xFFFFFFFFFFFF, 20, 12, *self.truth, [1, 0, 0, 0],
                                     0, 0, 0, nan, nan, nan, [nan] + [0] * 20, [nan] + [0] * 20, 0, 0, 100)
        elif t == "EKF_STATUS_REPORT":
            self.flags = msg.flags
        elif t == "GLOBAL_POSITION_INT":
            self.lat = msg.lat
        elif t == "HEARTBEAT" and msg.get_srcComponent() == 1:
            self.armed = bool(msg.base_mode & 128)

    def target(self, mask, p, v=(0, 0, 0), a=(0, 0, 0)):
        """A GUIDED target in LOCAL_NED with the given type mask."""
        self.m.mav.set_position_target_local_ned_send(0, 1, 1, 1, mask, *p, *v, *a, 0, 0)

    def start(self, altitude_m=1.0):
        """`fls fly`'s start-up: EKF initialised, origin until confirmed, healthy, GUIDED, arm, take off."""
        while not (self.flags and not self.flags & 1024):
            self.pump(0.1)
        while self.lat == 0:
            self.m.mav.set_gps_global_origin_send(1, int(HOME[0] * 1e7), int(HOME[1] * 1e7), 70000, 0)
            self.pump(0.5)
        while not (self.flags & 0x3f == 0x3f):
            self.pump(0.1)
        self.m.mav.command_long_send(1, 1, 176, 0, 1, 4, 0, 0, 0, 0, 0)
        self.pump(0.5)
        for _ in range(30):
            self.m.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
            self.pump(1.0)
            if self.armed:
                break
        self.m.mav.command_long_send(1, 1, 22, 0, 0, 0, 0, 0, 0, 0, altitude_m)
        self.pump(6)

    def land(self, wait_s=20):
        self.m.mav.command_long_send(1, 1, 21, 0, 0, 0, 0, 0, 0, 0, 0)
        for _ in range(wait_s):
            self.pump(1)
            if not self.armed:
                return
