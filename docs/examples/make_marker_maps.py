#!/usr/bin/env python3
"""Writes docs/examples/marker-map-3x1.json and marker-map-3x3.json and their 1:1 drilling templates
(run from the repository root: python3 docs/examples/make_marker_maps.py). Each layout is a seeded
random search: LEDs around a centre at 28-56 mm, neighbours 36-62 mm apart (never closer: two spots nearer than
~35 mm at 1.8 m pull each other's centroids), every marker >= 6 mm RMS per LED
from every other of its LED count and from its own relabellings after the best turn, scale and shift
(what `fls localize --map` needs to tell them apart: >= 2 px at 2 m with the innomaker camera)."""
import json, math, random
def order(pts):
    cx=sum(p[0] for p in pts)/len(pts); cy=sum(p[1] for p in pts)/len(pts)
    return sorted(pts,key=lambda p: math.atan2(p[1]-cy,p[0]-cx))
def sim_res(a,b):
    n=len(a); ac=[sum(p[i] for p in a)/n for i in (0,1)]; bc=[sum(p[i] for p in b)/n for i in (0,1)]
    re=im=pp=qq=0
    for p,q in zip(a,b):
        px,py=p[0]-ac[0],p[1]-ac[1]; qx,qy=q[0]-bc[0],q[1]-bc[1]
        re+=qx*px+qy*py; im+=qy*px-qx*py; pp+=px*px+py*py; qq+=qx*qx+qy*qy
    a2=(re*re+im*im)/(pp*pp); return math.sqrt(max(qq-a2*pp,0)/n)
def dist(a,b,same=False):
    n=len(a)
    if len(b)!=n: return 1e9
    best=1e9
    for k in range(1 if same else 0,n):
        s=[b[(i+k)%n] for i in range(n)]
        best=min(best, min(sim_res(s,a), sim_res(a,s)))
    return best
def shapes(n, count, seed, dmin=0.007, rmin=0.028, rmax=0.045, smin=0.040, smax=0.062):
    random.seed(seed); out=[]; tries=0
    while len(out)<count and tries<600000:
        tries+=1
        pts=[]
        for k in range(n):
            ang=k*2*math.pi/n+random.uniform(-0.3,0.3)*2*math.pi/n; r=random.uniform(rmin,rmax)
            pts.append((r*math.cos(ang),r*math.sin(ang)))
        pts=order(pts)
        sd=[math.dist(pts[i],pts[(i+1)%n]) for i in range(n)]
        if min(sd)<smin or max(sd)>smax: continue
        pts=[(round(x,4),round(y,4)) for x,y in pts]
        if dist(pts,pts,True)<dmin: continue
        if all(dist(pts,s)>=dmin for s in out): out.append(pts)
    return out
def place(shape, cx, cy, turn_deg):
    c,s=math.cos(math.radians(turn_deg)),math.sin(math.radians(turn_deg))
    return order([(round(c*x-s*y+cx,5), round(s*x+c*y+cy,5)) for x,y in shape])
S4=shapes(4,6,30,dmin=0.006,rmax=0.05,smax=0.07); S5=shapes(5,10,31,dmin=0.006,rmin=0.036,rmax=0.055,smin=0.038); S6=shapes(6,10,32,dmin=0.006,rmin=0.042,rmax=0.06,smin=0.036)
print(len(S4),len(S5),len(S6))
def marker(id_, shape, cx, cy, turn):
    return {"id": id_, "points_m": [[x,y,0.0] for x,y in place(shape,cx,cy,turn)]}
# 3 x 1 m: the letters' row (around marker y = 0; marker frame: x east, y south) every 0.4 m from
# x = -1.2 to 1.2, alternately 0.15 m north and south of the row (one under the takeoff spot at the
# origin), so that from 1 m up at least two markers are in view everywhere along it (one may be
# covered) and they are apart across the row as well as along it (the tilt about both axes is
# seen); and the parking lane of --fls K (letter y = -0.6, so marker y = +0.6) at x = -0.45, 0, 0.45.
row1 = []
for i, x in enumerate([-1.2, -0.8, -0.4, 0.0, 0.4, 0.8, 1.2]):
    y = 0.0 if x == 0.0 else (0.15 if i % 2 else -0.15)
    row1.append(("R%d" % i, x, y))
row2 = [("P%d" % i, x, 0.6) for i, x in enumerate([-0.45, 0.0, 0.45])]
pool3 = S4[:6] + S5[:4]
ms = [marker(n, pool3[k], x, y, 37 * k) for k, (n, x, y) in enumerate(row1 + row2)]
desc = ("3 x 1 m floor: 10 markers (6 with four LEDs, 4 with five): 7 along the letters' row every 0.4 m "
        "(x = -1.2 ... 1.2 m, alternately 0.15 m either side of it, one under the takeoff spot), 3 under the "
        "parking lane of --fls K (y = +0.6, x = -0.45, 0, 0.45). Map frame = the marker frame of "
        "docs/design.md section 2: x east, y south, z into the floor, origin under the takeoff spot.")
json.dump({"format":"fls-marker-map","version":1,"description":desc,"markers":ms},open("docs/examples/marker-map-3x1.json","w"),indent=1)
# 3 x 3 m: a 5 x 5 grid every 0.6 m (x, y = -1.2 ... 1.2), 4-, 5- and 6-LED markers.
ms=[]; pool=[(len(s),s) for s in S4+S5+S6]
k=0
for j,y in enumerate([-1.2,-0.6,0.0,0.6,1.2]):
    for i,x in enumerate([-1.2,-0.6,0.0,0.6,1.2]):
        n,s=pool[k]; ms.append(marker("G%d%d"%(j,i),s,x,y,53*k)); k+=1
desc=("3 x 3 m floor: 25 markers on a 0.6 m grid (x, y = -1.2 ... 1.2 m), 6 with four LEDs, 10 with five, 9 with six; "
      "map frame as docs/design.md section 2 (x east, y south, z into the floor), origin at the floor's centre.")
json.dump({"format":"fls-marker-map","version":1,"description":desc,"markers":ms},open("docs/examples/marker-map-3x3.json","w"),indent=1)
# Printable drilling templates, 1:1 (print at 100 %): one 100 x 100 mm square per marker, the LED
# centres as crosses, the id, and which way is map x (east) and y (south).
for name in ("marker-map-3x1", "marker-map-3x3"):
    m = json.load(open("docs/examples/%s.json" % name))
    cols = 4
    rows = (len(m["markers"]) + cols - 1) // cols
    w, h = cols * 110 + 10, rows * 120 + 10
    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%dmm" height="%dmm" viewBox="0 0 %d %d">' % (w, h, w, h),
           '<rect width="100%" height="100%" fill="white"/>']
    for k, mk in enumerate(m["markers"]):
        ox, oy = 10 + (k % cols) * 110, 15 + (k // cols) * 120
        pts = mk["points_m"]
        cx = sum(p[0] for p in pts) / len(pts); cy = sum(p[1] for p in pts) / len(pts)
        out.append('<rect x="%d" y="%d" width="100" height="100" fill="none" stroke="black" stroke-width="0.3"/>' % (ox, oy))
        out.append('<text x="%d" y="%d" font-size="5" font-family="sans-serif">%s: centre (%.3f, %.3f) m; x &#8594;, y &#8595;</text>'
                   % (ox, oy - 2, mk["id"], cx, cy))
        for p in pts:
            # y south is down on the page, as the camera sees it from above with yaw 0.
            u, v = ox + 50 + (p[0] - cx) * 1000, oy + 50 + (p[1] - cy) * 1000
            out.append('<path d="M%.2f %.2fh6M%.2f %.2fv6" stroke="black" stroke-width="0.25"/>' % (u - 3, v, u, v - 3))
            out.append('<circle cx="%.2f" cy="%.2f" r="2.5" fill="none" stroke="black" stroke-width="0.2"/>' % (u, v))
    out.append("</svg>")
    open("docs/examples/%s-templates.svg" % name, "w").write("\n".join(out) + "\n")
# The camera config of docs/examples/camera-config.json with the 3 x 1 m map embedded (`marker_map`):
# what `fls fly --position-source camera --camera-config` and `fls localize --config` take to
# localize over the field.
cam = json.load(open("docs/examples/camera-config.json"))
cam.pop("marker_points", None)
cam["marker_map"] = json.load(open("docs/examples/marker-map-3x1.json"))
json.dump(cam, open("docs/examples/camera-config-field-3x1.json", "w"), indent=1)
