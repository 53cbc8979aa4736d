#!/usr/bin/env python3
"""Times the original localizer's per-frame pipeline in OpenCV, for the comparison in
docs/benchmarks.md: threshold (> 0.8*255) -> findContours -> moments (m00 > 3, integer
centroids) -> atan2 sort -> solvePnP(AP3P). Frames are decoded first (decode excluded),
then each frame is timed on every pass with time.perf_counter_ns, one thread.

usage: scripts/bench-opencv-localize.py CAMERA.json FRAMES_DIR [--passes 5]
(CAMERA.json: camera_matrix, dist_coeffs, marker_points, as `fls localize --config` reads.)
Pin it like ours: taskset -c 1 scripts/bench-opencv-localize.py ...
"""
import argparse, glob, json, math, os, time
import cv2
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("config")
ap.add_argument("frames")
ap.add_argument("--passes", type=int, default=5)
a = ap.parse_args()
cv2.setNumThreads(1)
cfg = json.load(open(a.config))
K = np.array(cfg["camera_matrix"], dtype=np.float64)
D = np.array(cfg["dist_coeffs"], dtype=np.float64).reshape(-1)
M = np.array(cfg["marker_points"], dtype=np.float64)
files = sorted(glob.glob(os.path.join(a.frames, "*.png")))
imgs = [cv2.imread(f, cv2.IMREAD_GRAYSCALE) for f in files]


def pipeline(img):
    _, b = cv2.threshold(img, int(0.8 * 255), 255, cv2.THRESH_BINARY)
    cs, _ = cv2.findContours(b, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    pts = []
    for c in cs:
        m = cv2.moments(c)
        if m["m00"] > 3:
            pts.append((int(m["m10"] / m["m00"]), int(m["m01"] / m["m00"])))
    if len(pts) != 4:
        return None
    cx = sum(p[0] for p in pts) / 4.0
    cy = sum(p[1] for p in pts) / 4.0
    pts.sort(key=lambda p: math.atan2(p[1] - cy, p[0] - cx))
    ok, r, t = cv2.solvePnP(M, np.array(pts, dtype=np.float64), K, D, flags=cv2.SOLVEPNP_AP3P)
    return (r, t) if ok else None


times = []
for _ in range(a.passes):
    for img in imgs:
        t0 = time.perf_counter_ns()
        pipeline(img)
        times.append(time.perf_counter_ns() - t0)
times.sort()
q = lambda f: times[round((len(times) - 1) * f)] / 1000.0
print(f"median_us={q(0.5):.1f} p99_us={q(0.99):.1f} frames={len(imgs)}")
