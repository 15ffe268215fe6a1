#!/usr/bin/env python3
"""Independent float64 reference renderer for the `binary` and `phong` modes.

Written from SCENE_FORMAT.md (and the conventions of
references/coursework/README.md) alone, without looking at the renderer under
test. Pure Python 3, standard library only.

    python3 tests/reference/phong_reference.py SCENE.json OUT.ppm
            [--rows A:B] [--procs N]

Writes a binary P6 PPM. With --rows A:B only rows A..B-1 are rendered and the
output image is that band (height B-A), for comparing against a crop of a
reference. --procs (default 2) is the number of worker processes.

Conventions implemented (all float64):
- camera: forward = normalize(lookAt - position), right =
  normalize(cross(up, forward)), up' = cross(forward, right), vertical fov,
  one ray per pixel through (x+0.5, y+0.5), pixel (0,0) top-left; pinhole only.
- shapes: sphere, cylinder (center = geometric centre, axis normalised,
  height = HALF length, both caps closed), triangle (two-sided).
  Outward geometric normal: out of the solid / normalize((v1-v0)x(v2-v0)).
  The shading normal is flipped to face the incoming ray.
- secondary rays (shadow, reflected, refracted, straight-through) start at
  P + 1e-4 * N on the side of the surface they leave into.
- shadow rays: blocked by anything strictly between the point and the light;
  a surface with opacity o < 1 passes (1-o)*transmissionfilter (per crossing).
- phong local term: kd*C*ambient + sum_lights I*(kd*C*max(N.L,0) +
  ks*specularcolor*max(N.H,0)^n) [spec not gated by N.L] + emission.
- area lights: stratified grid of cell centres (cols = round(sqrt(n)),
  rows = ceil(n/cols), sample i in cell (i % cols, i // cols) along (u, v)),
  each sample like a point light of the full intensity, averaged; one-sided:
  nothing for dot(P - position, normalize(u x v)) <= 0.
- reflective (non-refractive): (1-r)*local + r*reflected.
- refractive: local + F*reflected + (1-F)*transmissionfilter*refracted, exact
  dielectric Fresnel, TIR -> local + reflected; entering iff D.Nout < 0.
- opacity o < 1: o*result + (1-o)*transmissionfilter*(straight-through ray),
  the straight-through ray counting as a bounce.
- bounces: camera ray depth 0; a secondary ray of depth d is traced only if
  d <= nbounces, otherwise it contributes black.
- output: tonemap(exposure*radiance) [linear clamp, reinhard, exponential,
  aces (Narkowicz)], then gamma (number g: v^(1/g) after clamping; "srgb":
  IEC 61966-2-1 curve), clamp, floor(255.999*v). binary: (255,0,0) / black.
"""

import json
import math
import sys

EPS = 1e-4          # secondary-ray offset along the normal
TMIN = 1e-9         # minimum accepted ray parameter
INF = float("inf")
sqrt = math.sqrt

# --------------------------------------------------------------------------
# scene globals (set by load_scene, inherited by forked workers)
SHAPES = []     # intersection records (tuples), see build_shapes
NORMALS = []    # per shape: data for the outward normal
MATS = []       # per shape: material dict
LIGHTS = []     # list of (samples[(x,y,z)], (ir,ig,ib) per sample, onesided)
CAM = None
MODE = "phong"
NBOUNCES = 8
BG = (0.0, 0.0, 0.0)
AMB = (0.0, 0.0, 0.0)
OPAQUE_ALL = True


def _norm(v):
    l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return (v[0] / l, v[1] / l, v[2] / l)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _vec3(x, default=None):
    if x is None:
        return default
    if isinstance(x, (int, float)):
        return (float(x),) * 3
    return (float(x[0]), float(x[1]), float(x[2]))


def make_material(m):
    m = m or {}
    if "texture" in m:
        sys.stderr.write("phong_reference: textures are not supported; using diffusecolor\n")
    mat = {
        "kd": float(m.get("kd", 1.0)),
        "ks": float(m.get("ks", 0.0)),
        "C": _vec3(m.get("diffusecolor"), (0.8, 0.8, 0.8)),
        "sc": _vec3(m.get("specularcolor"), (1.0, 1.0, 1.0)),
        "n": float(m.get("specularexponent", 32.0)),
        "refl": bool(m.get("isreflective", False)),
        "r": float(m.get("reflectivity", 0.0)),
        "refr": bool(m.get("isrefractive", False)),
        "ior": float(m.get("refractiveindex", 1.5)),
        "em": _vec3(m.get("emission"), (0.0, 0.0, 0.0)),
        "tf": _vec3(m.get("transmissionfilter"), (1.0, 1.0, 1.0)),
        "o": float(m.get("opacity", 1.0)),
    }
    return mat


def load_scene(path):
    global SHAPES, NORMALS, MATS, LIGHTS, CAM, MODE, NBOUNCES, BG, AMB, OPAQUE_ALL
    with open(path) as f:
        js = json.load(f)
    MODE = js.get("rendermode", "phong")
    if MODE not in ("binary", "phong"):
        raise SystemExit("phong_reference: rendermode %r not supported" % MODE)
    NBOUNCES = int(js.get("nbounces", 8))
    cam = js["camera"]
    sc = js["scene"]
    BG = _vec3(sc.get("backgroundcolor"), (0.0, 0.0, 0.0))
    AMB = _vec3(sc.get("ambientlight"), (0.0, 0.0, 0.0))

    W = int(cam["width"])
    H = int(cam["height"])
    pos = _vec3(cam["position"])
    look = _vec3(cam["lookAt"])
    up = _vec3(cam["upVector"])
    fwd = _norm(_sub(look, pos))
    right = _norm(_cross(up, fwd))
    up2 = _cross(fwd, right)
    th = math.tan(math.radians(float(cam["fov"])) / 2.0)
    tw = th * W / H
    if float(cam.get("aperture", 0.0)) > 0 or cam.get("type", "pinhole") == "thinlens":
        sys.stderr.write("phong_reference: thin lens not supported; rendering as pinhole\n")
    CAM = {
        "W": W, "H": H, "pos": pos, "fwd": fwd, "right": right, "up": up2,
        "th": th, "tw": tw,
        "exposure": float(cam.get("exposure", 1.0)),
        "tonemap": cam.get("tonemapping", "linear"),
        "gamma": cam.get("gamma", 1),
    }

    SHAPES, NORMALS, MATS = [], [], []
    for i, s in enumerate(sc.get("shapes", [])):
        t = s["type"]
        mat = make_material(s.get("material"))
        if t == "sphere":
            c = _vec3(s["center"])
            r = float(s["radius"])
            SHAPES.append((0, c[0], c[1], c[2], r * r, i))
            NORMALS.append((0, c, r))
        elif t == "triangle":
            v0 = _vec3(s["v0"])
            v1 = _vec3(s["v1"])
            v2 = _vec3(s["v2"])
            e1 = _sub(v1, v0)
            e2 = _sub(v2, v0)
            n = _norm(_cross(e1, e2))
            SHAPES.append((1, v0[0], v0[1], v0[2], e1[0], e1[1], e1[2], e2[0], e2[1], e2[2], i))
            NORMALS.append((1, n))
        elif t == "cylinder":
            c = _vec3(s["center"])
            a = _norm(_vec3(s["axis"]))
            r = float(s["radius"])
            h = float(s["height"])
            SHAPES.append((2, c[0], c[1], c[2], a[0], a[1], a[2], r * r, h, i))
            NORMALS.append((2, c, a, r, h))
        else:
            raise SystemExit("phong_reference: shape type %r not supported" % t)
        MATS.append(mat)
    OPAQUE_ALL = all(m["o"] >= 1.0 for m in MATS)

    LIGHTS = []
    for l in sc.get("lightsources", []):
        t = l.get("type", "pointlight")
        I = _vec3(l["intensity"])
        p = _vec3(l["position"])
        if t == "pointlight":
            LIGHTS.append(([p], I, None))
        elif t == "arealight":
            u = _vec3(l["u"])
            v = _vec3(l["v"])
            n = int(l.get("samples", 16))
            cols = int(round(math.sqrt(n)))
            if cols < 1:
                cols = 1
            rows = (n + cols - 1) // cols
            pts = []
            for k in range(n):
                cx = k % cols
                cy = k // cols
                a = 2.0 * (cx + 0.5) / cols - 1.0
                b = 2.0 * (cy + 0.5) / rows - 1.0
                pts.append((p[0] + a * u[0] + b * v[0],
                            p[1] + a * u[1] + b * v[1],
                            p[2] + a * u[2] + b * v[2]))
            nrm = _norm(_cross(u, v))
            Is = (I[0] / n, I[1] / n, I[2] / n)
            LIGHTS.append((pts, Is, (p, nrm)))
        else:
            raise SystemExit("phong_reference: light type %r not supported" % t)


# --------------------------------------------------------------------------
# intersection

def intersect(ox, oy, oz, dx, dy, dz):
    """Closest hit with t > TMIN: returns (t, shape index, part) or None.
    part: 0 sphere/triangle, 1 cylinder body, 2 top cap (+axis), 3 bottom cap."""
    best = INF
    bi = -1
    part = 0
    dd = dx * dx + dy * dy + dz * dz
    for s in SHAPES:
        k = s[0]
        if k == 1:
            _, x0, y0, z0, e1x, e1y, e1z, e2x, e2y, e2z, idx = s
            px = dy * e2z - dz * e2y
            py = dz * e2x - dx * e2z
            pz = dx * e2y - dy * e2x
            det = e1x * px + e1y * py + e1z * pz
            if -1e-14 < det < 1e-14:
                continue
            inv = 1.0 / det
            tx = ox - x0
            ty = oy - y0
            tz = oz - z0
            u = (tx * px + ty * py + tz * pz) * inv
            if u < 0.0 or u > 1.0:
                continue
            qx = ty * e1z - tz * e1y
            qy = tz * e1x - tx * e1z
            qz = tx * e1y - ty * e1x
            v = (dx * qx + dy * qy + dz * qz) * inv
            if v < 0.0 or u + v > 1.0:
                continue
            t = (e2x * qx + e2y * qy + e2z * qz) * inv
            if TMIN < t < best:
                best = t
                bi = idx
                part = 0
        elif k == 0:
            _, cx, cy, cz, r2, idx = s
            lx = ox - cx
            ly = oy - cy
            lz = oz - cz
            b = lx * dx + ly * dy + lz * dz
            c = lx * lx + ly * ly + lz * lz - r2
            disc = b * b - dd * c
            if disc < 0.0:
                continue
            sq = sqrt(disc)
            t = (-b - sq) / dd
            if t <= TMIN:
                t = (-b + sq) / dd
            if TMIN < t < best:
                best = t
                bi = idx
                part = 0
        else:
            _, cx, cy, cz, ax, ay, az, r2, h, idx = s
            lx = ox - cx
            ly = oy - cy
            lz = oz - cz
            da = dx * ax + dy * ay + dz * az
            la = lx * ax + ly * ay + lz * az
            qx = dx - da * ax
            qy = dy - da * ay
            qz = dz - da * az
            wx = lx - la * ax
            wy = ly - la * ay
            wz = lz - la * az
            a = qx * qx + qy * qy + qz * qz
            if a > 1e-18:
                b = qx * wx + qy * wy + qz * wz
                c = wx * wx + wy * wy + wz * wz - r2
                disc = b * b - a * c
                if disc >= 0.0:
                    sq = sqrt(disc)
                    t = (-b - sq) / a
                    if TMIN < t < best and -h <= la + t * da <= h:
                        best = t
                        bi = idx
                        part = 1
                    else:
                        t = (-b + sq) / a
                        if TMIN < t < best and -h <= la + t * da <= h:
                            best = t
                            bi = idx
                            part = 1
            if da > 1e-18 or da < -1e-18:
                # top cap at +h, bottom at -h (axis coordinate relative to centre)
                t = (h - la) / da
                if TMIN < t < best:
                    ex = wx + t * qx
                    ey = wy + t * qy
                    ez = wz + t * qz
                    if ex * ex + ey * ey + ez * ez <= r2:
                        best = t
                        bi = idx
                        part = 2
                t = (-h - la) / da
                if TMIN < t < best:
                    ex = wx + t * qx
                    ey = wy + t * qy
                    ez = wz + t * qz
                    if ex * ex + ey * ey + ez * ez <= r2:
                        best = t
                        bi = idx
                        part = 3
    if bi < 0:
        return None
    return best, bi, part


def all_hits(s, ox, oy, oz, dx, dy, dz, tmax):
    """All ray parameters in (TMIN, tmax) at which the ray crosses shape s."""
    k = s[0]
    out = []
    dd = dx * dx + dy * dy + dz * dz
    if k == 1:
        _, x0, y0, z0, e1x, e1y, e1z, e2x, e2y, e2z, idx = s
        px = dy * e2z - dz * e2y
        py = dz * e2x - dx * e2z
        pz = dx * e2y - dy * e2x
        det = e1x * px + e1y * py + e1z * pz
        if -1e-14 < det < 1e-14:
            return out
        inv = 1.0 / det
        tx = ox - x0
        ty = oy - y0
        tz = oz - z0
        u = (tx * px + ty * py + tz * pz) * inv
        if u < 0.0 or u > 1.0:
            return out
        qx = ty * e1z - tz * e1y
        qy = tz * e1x - tx * e1z
        qz = tx * e1y - ty * e1x
        v = (dx * qx + dy * qy + dz * qz) * inv
        if v < 0.0 or u + v > 1.0:
            return out
        t = (e2x * qx + e2y * qy + e2z * qz) * inv
        if TMIN < t < tmax:
            out.append(t)
    elif k == 0:
        _, cx, cy, cz, r2, idx = s
        lx = ox - cx
        ly = oy - cy
        lz = oz - cz
        b = lx * dx + ly * dy + lz * dz
        c = lx * lx + ly * ly + lz * lz - r2
        disc = b * b - dd * c
        if disc < 0.0:
            return out
        sq = sqrt(disc)
        for t in ((-b - sq) / dd, (-b + sq) / dd):
            if TMIN < t < tmax:
                out.append(t)
    else:
        _, cx, cy, cz, ax, ay, az, r2, h, idx = s
        lx = ox - cx
        ly = oy - cy
        lz = oz - cz
        da = dx * ax + dy * ay + dz * az
        la = lx * ax + ly * ay + lz * az
        qx = dx - da * ax
        qy = dy - da * ay
        qz = dz - da * az
        wx = lx - la * ax
        wy = ly - la * ay
        wz = lz - la * az
        a = qx * qx + qy * qy + qz * qz
        if a > 1e-18:
            b = qx * wx + qy * wy + qz * wz
            c = wx * wx + wy * wy + wz * wz - r2
            disc = b * b - a * c
            if disc >= 0.0:
                sq = sqrt(disc)
                for t in ((-b - sq) / a, (-b + sq) / a):
                    if TMIN < t < tmax and -h <= la + t * da <= h:
                        out.append(t)
        if da > 1e-18 or da < -1e-18:
            for hh in (h, -h):
                t = (hh - la) / da
                if TMIN < t < tmax:
                    ex = wx + t * qx
                    ey = wy + t * qy
                    ez = wz + t * qz
                    if ex * ex + ey * ey + ez * ez <= r2:
                        out.append(t)
    return out


def shadow_transmittance(ox, oy, oz, lx, ly, lz):
    """Fraction of light reaching (lx,ly,lz) from (ox,oy,oz): None if fully
    blocked, else (tr, tg, tb). Blocked by anything strictly between."""
    dx = lx - ox
    dy = ly - oy
    dz = lz - oz
    dist = sqrt(dx * dx + dy * dy + dz * dz)
    dx /= dist
    dy /= dist
    dz /= dist
    if OPAQUE_ALL:
        # any-hit test
        h = intersect(ox, oy, oz, dx, dy, dz)
        if h is not None and h[0] < dist:
            return None
        return (1.0, 1.0, 1.0)
    tr = tg = tb = 1.0
    for s in SHAPES:
        hits = all_hits(s, ox, oy, oz, dx, dy, dz, dist)
        if not hits:
            continue
        m = MATS[s[-1]]
        o = m["o"]
        if o >= 1.0:
            return None
        f = 1.0 - o
        tf = m["tf"]
        for _ in hits:
            tr *= f * tf[0]
            tg *= f * tf[1]
            tb *= f * tf[2]
    if tr == 0.0 and tg == 0.0 and tb == 0.0:
        return None
    return (tr, tg, tb)


def outward_normal(i, part, px, py, pz):
    nd = NORMALS[i]
    k = nd[0]
    if k == 0:
        c, r = nd[1], nd[2]
        return ((px - c[0]) / r, (py - c[1]) / r, (pz - c[2]) / r)
    if k == 1:
        return nd[1]
    c, a, r, h = nd[1], nd[2], nd[3], nd[4]
    if part == 2:
        return a
    if part == 3:
        return (-a[0], -a[1], -a[2])
    qx = px - c[0]
    qy = py - c[1]
    qz = pz - c[2]
    y = qx * a[0] + qy * a[1] + qz * a[2]
    nx = qx - y * a[0]
    ny = qy - y * a[1]
    nz = qz - y * a[2]
    l = sqrt(nx * nx + ny * ny + nz * nz)
    return (nx / l, ny / l, nz / l)


# --------------------------------------------------------------------------
# shading

def trace(ox, oy, oz, dx, dy, dz, depth):
    hit = intersect(ox, oy, oz, dx, dy, dz)
    if hit is None:
        return BG
    t, i, part = hit
    px = ox + t * dx
    py = oy + t * dy
    pz = oz + t * dz
    no = outward_normal(i, part, px, py, pz)
    ddn = dx * no[0] + dy * no[1] + dz * no[2]
    if ddn > 0.0:
        nx, ny, nz = -no[0], -no[1], -no[2]
    else:
        nx, ny, nz = no
    m = MATS[i]
    kd = m["kd"]
    ks = m["ks"]
    C = m["C"]
    sc = m["sc"]
    sn = m["n"]
    em = m["em"]
    kdr = kd * C[0]
    kdg = kd * C[1]
    kdb = kd * C[2]
    ksr = ks * sc[0]
    ksg = ks * sc[1]
    ksb = ks * sc[2]

    # local term
    lr = kdr * AMB[0] + em[0]
    lg = kdg * AMB[1] + em[1]
    lb = kdb * AMB[2] + em[2]
    vx, vy, vz = -dx, -dy, -dz
    vl = sqrt(vx * vx + vy * vy + vz * vz)
    vx /= vl
    vy /= vl
    vz /= vl
    for pts, I, onesided in LIGHTS:
        if onesided is not None:
            lp, ln = onesided
            if (px - lp[0]) * ln[0] + (py - lp[1]) * ln[1] + (pz - lp[2]) * ln[2] <= 0.0:
                continue
        Ir, Ig, Ib = I
        for (qx, qy, qz) in pts:
            Lx = qx - px
            Ly = qy - py
            Lz = qz - pz
            Ld = sqrt(Lx * Lx + Ly * Ly + Lz * Lz)
            Lx /= Ld
            Ly /= Ld
            Lz /= Ld
            NL = nx * Lx + ny * Ly + nz * Lz
            if NL >= 0.0:
                sx, sy, sz = px + EPS * nx, py + EPS * ny, pz + EPS * nz
            else:
                sx, sy, sz = px - EPS * nx, py - EPS * ny, pz - EPS * nz
            tr = shadow_transmittance(sx, sy, sz, qx, qy, qz)
            if tr is None:
                continue
            diff = NL if NL > 0.0 else 0.0
            spec = 0.0
            if ks != 0.0:
                hx = Lx + vx
                hy = Ly + vy
                hz = Lz + vz
                hl = sqrt(hx * hx + hy * hy + hz * hz)
                if hl > 0.0:
                    NH = (nx * hx + ny * hy + nz * hz) / hl
                    if NH > 0.0:
                        spec = NH ** sn
            lr += Ir * tr[0] * (kdr * diff + ksr * spec)
            lg += Ig * tr[1] * (kdg * diff + ksg * spec)
            lb += Ib * tr[2] * (kdb * diff + ksb * spec)

    nd = depth + 1
    if m["refr"]:
        # refraction: local + F*reflected + (1-F)*tf*refracted
        entering = ddn < 0.0
        if entering:
            n1, n2 = 1.0, m["ior"]
        else:
            n1, n2 = m["ior"], 1.0
        dl = sqrt(dx * dx + dy * dy + dz * dz)
        ux, uy, uz = dx / dl, dy / dl, dz / dl
        cosi = -(ux * nx + uy * ny + uz * nz)
        eta = n1 / n2
        sin2t = eta * eta * (1.0 - cosi * cosi)
        # reflected direction
        rx = ux + 2.0 * cosi * nx
        ry = uy + 2.0 * cosi * ny
        rz = uz + 2.0 * cosi * nz
        if sin2t > 1.0:
            F = 1.0
            cost = 0.0
        else:
            cost = sqrt(1.0 - sin2t)
            rs = (n1 * cosi - n2 * cost) / (n1 * cosi + n2 * cost)
            rp = (n1 * cost - n2 * cosi) / (n1 * cost + n2 * cosi)
            F = 0.5 * (rs * rs + rp * rp)
        if nd <= NBOUNCES:
            cr, cg, cb = trace(px + EPS * nx, py + EPS * ny, pz + EPS * nz, rx, ry, rz, nd)
            resr = lr + F * cr
            resg = lg + F * cg
            resb = lb + F * cb
            if F < 1.0:
                k = eta * cosi - cost
                tx = eta * ux + k * nx
                ty = eta * uy + k * ny
                tz = eta * uz + k * nz
                tl = sqrt(tx * tx + ty * ty + tz * tz)
                tx /= tl
                ty /= tl
                tz /= tl
                tr_, tg_, tb_ = trace(px - EPS * nx, py - EPS * ny, pz - EPS * nz, tx, ty, tz, nd)
                tf = m["tf"]
                w = 1.0 - F
                resr += w * tf[0] * tr_
                resg += w * tf[1] * tg_
                resb += w * tf[2] * tb_
        else:
            resr, resg, resb = lr, lg, lb
    elif m["refl"]:
        r = m["r"]
        if nd <= NBOUNCES:
            dn = dx * nx + dy * ny + dz * nz
            rx = dx - 2.0 * dn * nx
            ry = dy - 2.0 * dn * ny
            rz = dz - 2.0 * dn * nz
            cr, cg, cb = trace(px + EPS * nx, py + EPS * ny, pz + EPS * nz, rx, ry, rz, nd)
        else:
            cr = cg = cb = 0.0
        resr = (1.0 - r) * lr + r * cr
        resg = (1.0 - r) * lg + r * cg
        resb = (1.0 - r) * lb + r * cb
    else:
        resr, resg, resb = lr, lg, lb

    o = m["o"]
    if o < 1.0:
        if nd <= NBOUNCES:
            cr, cg, cb = trace(px - EPS * nx, py - EPS * ny, pz - EPS * nz, dx, dy, dz, nd)
        else:
            cr = cg = cb = 0.0
        tf = m["tf"]
        w = 1.0 - o
        resr = o * resr + w * tf[0] * cr
        resg = o * resg + w * tf[1] * cg
        resb = o * resb + w * tf[2] * cb
    return (resr, resg, resb)


# --------------------------------------------------------------------------
# output transform

def _aces(v):
    return (v * (2.51 * v + 0.03)) / (v * (2.43 * v + 0.59) + 0.14)


def _srgb(v):
    if v <= 0.0031308:
        return 12.92 * v
    return 1.055 * v ** (1.0 / 2.4) - 0.055


def encode(c):
    exp = CAM["exposure"]
    tm = CAM["tonemap"]
    g = CAM["gamma"]
    out = []
    for x in c:
        v = exp * x
        if tm == "linear":
            pass
        elif tm == "reinhard":
            v = v / (1.0 + v)
        elif tm == "exponential":
            v = 1.0 - math.exp(-v)
        elif tm == "aces":
            v = _aces(v)
        else:
            raise SystemExit("phong_reference: unknown tonemapping %r" % tm)
        v = 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)
        if isinstance(g, str):
            if g.lower() != "srgb":
                raise SystemExit("phong_reference: unknown gamma %r" % g)
            v = _srgb(v)
        else:
            gf = float(g)
            if gf != 1.0:
                v = v ** (1.0 / gf)
        v = 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)
        out.append(int(math.floor(255.999 * v)))
    return out


def render_row(y):
    W = CAM["W"]
    H = CAM["H"]
    ox, oy, oz = CAM["pos"]
    fx, fy, fz = CAM["fwd"]
    rx, ry, rz = CAM["right"]
    ux, uy, uz = CAM["up"]
    th = CAM["th"]
    tw = CAM["tw"]
    sy = (1.0 - 2.0 * (y + 0.5) / H) * th
    row = bytearray(3 * W)
    binary = MODE == "binary"
    for x in range(W):
        sx = (2.0 * (x + 0.5) / W - 1.0) * tw
        dx = fx + sx * rx + sy * ux
        dy = fy + sx * ry + sy * uy
        dz = fz + sx * rz + sy * uz
        l = sqrt(dx * dx + dy * dy + dz * dz)
        dx /= l
        dy /= l
        dz /= l
        if binary:
            if intersect(ox, oy, oz, dx, dy, dz) is not None:
                row[3 * x] = 255
            continue
        c = trace(ox, oy, oz, dx, dy, dz, 0)
        r, g, b = encode(c)
        row[3 * x] = r
        row[3 * x + 1] = g
        row[3 * x + 2] = b
    return bytes(row)


def main(argv):
    args = []
    rows = None
    procs = 2
    i = 1
    while i < len(argv):
        a = argv[i]
        if a == "--rows":
            rows = argv[i + 1]
            i += 2
            continue
        if a == "--procs":
            procs = int(argv[i + 1])
            i += 2
            continue
        args.append(a)
        i += 1
    if len(args) != 2:
        sys.stderr.write(__doc__)
        return 2
    load_scene(args[0])
    W, H = CAM["W"], CAM["H"]
    y0, y1 = 0, H
    if rows:
        a, b = rows.split(":")
        y0 = int(a) if a else 0
        y1 = int(b) if b else H
        y0 = max(0, min(H, y0))
        y1 = max(y0, min(H, y1))
    ys = list(range(y0, y1))
    if procs > 1 and len(ys) > 1:
        import multiprocessing as mp
        ctx = mp.get_context("fork")
        with ctx.Pool(procs) as pool:
            data = pool.map(render_row, ys, chunksize=max(1, len(ys) // (procs * 16)))
    else:
        data = [render_row(y) for y in ys]
    with open(args[1], "wb") as f:
        f.write(b"P6\n%d %d\n255\n" % (W, len(ys)))
        for r in data:
            f.write(r)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
