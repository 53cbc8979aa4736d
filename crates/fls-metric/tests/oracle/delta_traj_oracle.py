"""Independent Δ_Traj oracle for the fls-metric tests (numpy + scipy, no fls code).

usage: delta_traj_oracle.py TRAJECTORY.json (--flight FLIGHT.csv | --vicon VICON.json) [--window T0:T1]
Prints one JSON object; distances in millimetres. Every forward/reverse distance is computed twice,
by scipy's cKDTree (as the reference script does) and by brute force with numpy, and the two must agree.
"""
import argparse, csv, json, sys
import numpy as np
from scipy.spatial import cKDTree


def traj_points(t, lit_only=False):
    pts = [] if lit_only else [t["start_position"]]
    for s in t["segments"]:
        if lit_only and s["state"] != "LIT":
            continue
        pts += s["position"]
    return np.array(pts, float)


def brute(a, b):
    # For each row of a, distance to the nearest row of b (chunked to bound memory).
    out = np.empty(len(a))
    for i in range(0, len(a), 512):
        d = np.sqrt(((a[i:i + 512, None, :] - b[None, :, :]) ** 2).sum(-1))
        out[i:i + 512] = d.min(1)
    return out


def forms(flown, plan):
    f = flown - flown.mean(0)
    p = plan - plan.mean(0)
    fwd, _ = cKDTree(p).query(f)
    rev, _ = cKDTree(f).query(p)
    assert np.allclose(fwd, brute(f, p), rtol=0, atol=1e-12), "cKDTree and brute force disagree (forward)"
    assert np.allclose(rev, brute(p, f), rtol=0, atol=1e-12), "cKDTree and brute force disagree (reverse)"
    rms = lambda d: float(np.sqrt(np.mean(d ** 2)))
    return {
        "flown_samples": int(len(f)),
        "trajectory_points": int(len(p)),
        "delta_traj_mm": rms(fwd) * 1e3,
        "reverse_rms_mm": rms(rev) * 1e3,
        "chamfer_mm": 0.5 * (rms(fwd) + rms(rev)) * 1e3,
        "hausdorff_mm": float(max(fwd.max(), rev.max())) * 1e3,
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("trajectory")
    ap.add_argument("--flight")
    ap.add_argument("--vicon")
    ap.add_argument("--window")
    a = ap.parse_args()
    t = json.load(open(a.trajectory))
    w = None
    if a.window:
        t0, t1 = (float(v) for v in a.window.split(":"))
        w = lambda ts: t0 <= ts <= t1
    out = {}
    if a.vicon:
        frames = json.load(open(a.vicon))["frames"]
        flown = np.array([fr["tvec"] for fr in frames if w is None or w(fr["t_s"])], float)
        out["paper"] = forms(flown, traj_points(t))
    else:
        rows = list(csv.DictReader(open(a.flight)))
        keep = lambda r: w is None or w(float(r["t_s"]))
        xyz = lambda r: [float(r["x_m"]), float(r["y_m"]), float(r["z_m"])]
        traj = np.array([xyz(r) for r in rows if r["phase"] == "trajectory" and keep(r)])
        lit = np.array([xyz(r) for r in rows if r["led"] in ("1", "true", "True") and keep(r)])
        out["paper"] = forms(traj, traj_points(t))
        out["lit"] = forms(lit, traj_points(t, True))
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
