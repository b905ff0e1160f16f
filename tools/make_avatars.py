#!/usr/bin/env python3
"""Generates the shipped avatars (assets/avatars/*.glb) from primitives, standard library only.

    python3 tools/make_avatars.py [OUT_DIR]      (default: assets/avatars next to this script)

Two heads, glTF 2.0 (metres, +y up, the face looking toward +z; x is the subject's left):
  mannequin.glb  near-human proportions: a tapered head, nose ridge, brows, lips, ears, hair cap
  cartoon.glb    stylised: a round head, large eyes, a small mouth, round ears, a hair quiff

Each is built the same way: the face is a height field on a 2.5 mm grid over the front of the
head's surface, with the eye openings cut out (rims moved onto ellipses) and the mouth as a slit (its two lips 0.6 mm
apart, so the preparation sees them as separate edges); the rest of the head is a shell behind
the face's rim; behind each opening a dark dish (the eye sockets, the mouth's inside) so that no
background shows through, eyeballs (sclera, iris, pupil) and upper teeth. The 17 feature
points are marker nodes named as in core/features.h, placed on face vertices. Materials are
base colours only (given here in sRGB, stored linear as glTF asks): skin, lips, brows,
hair, sclera, iris, pupil, mouth, teeth, and socket (the mouth's colour: its own material so
that the firmware paints the closing lid over the sockets as over the eyeballs, docs/avatars.md).

Deterministic: the same script writes the same bytes (docs: assets/avatars/README.md).
"""

import json
import math
import os
import struct
import sys

STEP = 2.5  # face grid, mm

FEATURES = [
    "r_eye_outer", "r_eye_inner", "r_eye_top", "r_eye_bottom",
    "l_eye_outer", "l_eye_inner", "l_eye_top", "l_eye_bottom",
    "r_brow_outer", "r_brow_inner", "l_brow_outer", "l_brow_inner",
    "mouth_right", "mouth_left", "lip_top", "lip_bottom", "nose_tip",
]


def smoothstep(e0, e1, x):
    t = min(max((x - e0) / (e1 - e0), 0.0), 1.0)
    return t * t * (3 - 2 * t)


class Head:
    """One head's shape and look; all lengths in mm."""

    def __init__(self, **kw):
        self.__dict__.update(kw)

    # The head's base surface: an ellipsoid whose half-width narrows toward the chin.
    def width(self, sy):
        return self.rx * (1 - self.taper * smoothstep(0.0, -1.0, sy) ** 1.5)

    def depth(self, sy):
        return self.rz * (1 - 0.5 * self.taper * smoothstep(0.0, -1.0, sy) ** 1.5)

    def base_z(self, x, y):
        sy = y / self.ry
        w = self.width(sy)
        q = 1 - (x / w) ** 2 - sy ** 2
        return self.depth(sy) * math.sqrt(max(q, 0.0))

    def in_face(self, x, y):
        sy = y / self.ry
        q = 1 - (x / self.width(sy)) ** 2 - sy ** 2
        return q > self.face_rim ** 2

    # The face: the base surface with the nose, brow ridges and cheeks added (local bumps that
    # vanish well inside the face's rim, so the face meets the shell behind it).
    def face_z(self, x, y):
        z = self.base_z(x, y)
        nx, ny = 0.0, self.nose_y
        if self.nose_ridge:
            # a ridge from between the eyes down to the tip
            t = min(max((y - ny) / (self.eye_y - ny), 0.0), 1.0)
            ridge = self.nose_h * (1 - 0.55 * t) * math.exp(-(x * x) / (2 * (5 + 3 * (1 - t)) ** 2))
            ridge *= smoothstep(self.eye_y + 5, self.eye_y - 5, y) * smoothstep(ny - 14, ny - 2, y)
            z += ridge
        else:
            z += self.nose_h * math.exp(-((x - nx) ** 2 + (y - ny) ** 2) / (2 * self.nose_r ** 2))
        for s in (-1, 1):
            bx = s * self.eye_x
            z += self.brow_h * math.exp(-((x - bx) ** 2) / 400 - ((y - self.brow_y) ** 2) / 30)
            z += self.cheek_h * math.exp(-((x - s * (self.eye_x + 5)) ** 2 + (y - self.cheek_y) ** 2) / 300)
        return z

    def in_eye(self, x, y):
        for s in (-1, 1):
            u = (x - s * self.eye_x) / self.eye_ax
            v = (y - self.eye_y) / self.eye_ay
            if u * u + v * v < 1:
                return True
        return False

    def lip_material(self, x, y):
        u = x / (self.mouth_w + 2)
        v = (y - self.mouth_y) / self.lip_h
        return u * u + v * v < 1


class Mesh:
    def __init__(self):
        self.pos = []   # (x, y, z) mm
        self.tris = {}  # material -> [(a, b, c)]

    def add(self, p):
        self.pos.append(p)
        return len(self.pos) - 1

    def tri(self, material, a, b, c, toward=None):
        """A triangle; `toward` (a direction) decides its winding: counter-clockwise seen
        from there (the triangle's outside)."""
        if toward is not None:
            pa, pb, pc = self.pos[a], self.pos[b], self.pos[c]
            n = cross(sub(pb, pa), sub(pc, pa))
            if dot(n, toward) < 0:
                b, c = c, b
        self.tris.setdefault(material, []).append((a, b, c))


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def grid_coord(k):
    return round(k * STEP, 4)


def build_face(h, mesh, markers):
    """The face height field with the eye openings and the mouth slit; fills `markers`."""
    kx = int(h.rx / STEP) + 1
    ky = int(h.ry / STEP) + 1
    mouth_row = round(h.mouth_y / STEP)
    mw = h.mouth_w
    vid = {}

    def vertex(i, j, lip=0):
        # lip: +1 the upper lip's copy of a slit vertex, -1 the lower lip's, 0 elsewhere
        x, y = grid_coord(i), grid_coord(j)
        slit = j == mouth_row and abs(x) < mw - 1e-6
        key = (i, j, lip if slit else 0)
        if key not in vid:
            off = 0.3 * key[2] if slit else 0.0
            vid[key] = mesh.add((x, y + off, h.face_z(x, y)))
        return vid[key]

    for j in range(-ky, ky):
        for i in range(-kx, kx):
            corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
            if not all(h.in_face(grid_coord(a), grid_coord(b)) for a, b in corners):
                continue
            cx, cy = grid_coord(i) + STEP / 2, grid_coord(j) + STEP / 2
            if h.in_eye(cx, cy):
                continue
            lip = 1 if j == mouth_row else (-1 if j + 1 == mouth_row else 0)
            v = [vertex(a, b, lip) for a, b in corners]
            if h.lip_material(cx, cy):
                m = "lips"
            elif h.brow_band(cx, cy):
                m = "brows"
            else:
                m = "skin"
            mesh.tri(m, v[0], v[1], v[2], (0, 0, 1))
            mesh.tri(m, v[0], v[2], v[3], (0, 0, 1))

    # The eye openings' rims onto their ellipses (the cut follows the grid's cells): each
    # vertex of a cut cell moves along the ray from its eye's centre, in the ellipse's
    # normalised coordinates, onto the ellipse (the feature points are on it already).
    rim = set()
    for j in range(-ky, ky):
        for i in range(-kx, kx):
            cx, cy = grid_coord(i) + STEP / 2, grid_coord(j) + STEP / 2
            if h.in_eye(cx, cy):
                rim.update((a, b, 0) for a, b in ((i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)))
    for key in sorted(rim):
        if key not in vid:
            continue
        x, y = grid_coord(key[0]), grid_coord(key[1])
        s = 1 if x > 0 else -1
        u, v = (x - s * h.eye_x) / h.eye_ax, (y - h.eye_y) / h.eye_ay
        r = math.sqrt(u * u + v * v)
        if r < 1e-6:
            continue
        x, y = s * h.eye_x + h.eye_ax * u / r, h.eye_y + h.eye_ay * v / r
        mesh.pos[vid[key]] = (x, y, h.face_z(x, y))

    def at(name, x, y, lip=0):
        i, j = round(x / STEP), round(y / STEP)
        key = (i, j, lip if (j == mouth_row and abs(grid_coord(i)) < mw - 1e-6) else 0)
        assert key in vid, (name, key)
        markers[name] = mesh.pos[vid[key]]

    for s, side in ((-1, "r"), (1, "l")):
        ex = s * h.eye_x
        at(side + "_eye_outer", ex + s * h.eye_ax, h.eye_y)
        at(side + "_eye_inner", ex - s * h.eye_ax, h.eye_y)
        at(side + "_eye_top", ex, h.eye_y + h.eye_ay)
        at(side + "_eye_bottom", ex, h.eye_y - h.eye_ay)
        at(side + "_brow_outer", ex + s * h.brow_dx, h.brow_y)
        at(side + "_brow_inner", ex - s * h.brow_dx, h.brow_y)
    at("mouth_right", -mw, h.mouth_y)
    at("mouth_left", mw, h.mouth_y)
    at("lip_top", 0, h.mouth_y, 1)
    at("lip_bottom", 0, h.mouth_y, -1)
    at("nose_tip", 0, h.nose_y)


def ellipsoid(mesh, c, r, nu, nv, material_of, inward=False, keep=None):
    """A UV ellipsoid about centre `c`, radii `r`; material_of(direction) names each
    triangle's material (None: left out); keep(direction) filters triangles."""
    idx = {}
    for a in range(nu + 1):
        th = math.pi * a / nu
        for b in range(nv):
            ph = 2 * math.pi * b / nv
            d = (math.sin(th) * math.sin(ph), math.cos(th), math.sin(th) * math.cos(ph))
            idx[(a, b)] = mesh.add(tuple(c[k] + r[k] * d[k] for k in range(3)))
    for a in range(nu):
        for b in range(nv):
            q = [(a, b), (a, (b + 1) % nv), (a + 1, (b + 1) % nv), (a + 1, b)]
            th = math.pi * (a + 0.5) / nu
            ph = 2 * math.pi * (b + 0.5) / nv
            d = (math.sin(th) * math.sin(ph), math.cos(th), math.sin(th) * math.cos(ph))
            if keep is not None and not keep(d):
                continue
            m = material_of(d)
            if m is None:
                continue
            out = tuple(-v for v in d) if inward else d
            for t in ((0, 1, 2), (0, 2, 3)):
                ia, ib, ic = (idx[q[t[0]]], idx[q[t[1]]], idx[q[t[2]]])
                if len({ia, ib, ic}) < 3 or len({mesh.pos[ia], mesh.pos[ib], mesh.pos[ic]}) < 3:
                    continue  # degenerate at the poles
                mesh.tri(m, ia, ib, ic, out)


def eyeball(mesh, c, R, pupil, iris, segments=32):
    """The front of an eyeball, its pole toward the viewer (+z): rings at the pupil's and
    the iris's edges, so both are round; the sclera out to 72 degrees from the pole."""
    rings = [(0.5 * pupil, "pupil"), (pupil, "pupil"), (0.5 * (pupil + iris), "iris"),
             (iris, "iris")]
    for k in range(1, 5):
        rings.append((iris + (1.25 - iris) * k / 4, "sclera"))
    pole = mesh.add((c[0], c[1], c[2] + R))
    prev = None
    for th, material in rings:
        ring = [mesh.add((c[0] + R * math.sin(th) * math.cos(2 * math.pi * k / segments),
                          c[1] + R * math.sin(th) * math.sin(2 * math.pi * k / segments),
                          c[2] + R * math.cos(th))) for k in range(segments)]
        for k in range(segments):
            k1 = (k + 1) % segments
            if prev is None:
                mesh.tri(material, pole, ring[k], ring[k1], (0, 0, 1))
            else:
                mesh.tri(material, prev[k], ring[k], ring[k1], (0, 0, 1))
                mesh.tri(material, prev[k], ring[k1], prev[k1], (0, 0, 1))
        prev = ring


def dish(h, mesh, cx, cy, ax, ay, depth, material):
    """A bowl following the face 0.8 mm behind it: what shows through an opening."""
    pts = {}
    n = 14
    for a in range(n + 1):
        for b in range(n + 1):
            u = -1 + 2 * a / n
            v = -1 + 2 * b / n
            x, y = cx + ax * u, cy + ay * v
            bowl = depth * math.sqrt(max(0.0, 1 - u * u - v * v))
            pts[(a, b)] = mesh.add((x, y, h.face_z(x, y) - 0.8 - bowl))
    for a in range(n):
        for b in range(n):
            u = -1 + 2 * (a + 0.5) / n
            v = -1 + 2 * (b + 0.5) / n
            if u * u + v * v > 1.1:
                continue
            q = [pts[(a, b)], pts[(a + 1, b)], pts[(a + 1, b + 1)], pts[(a, b + 1)]]
            mesh.tri(material, q[0], q[1], q[2], (0, 0, 1))
            mesh.tri(material, q[0], q[2], q[3], (0, 0, 1))


def build(h):
    mesh = Mesh()
    markers = {}
    build_face(h, mesh, markers)

    # The shell behind the face's rim (overlapping it, 0.3 mm inside), the rest of the head.
    def shell_point_ok(d):
        return d[2] < h.face_rim + 0.12

    nu, nv = 30, 48
    idx = {}
    for a in range(nu + 1):
        th = math.pi * a / nu
        for b in range(nv):
            ph = 2 * math.pi * b / nv
            sy = math.cos(th)
            d = (math.sin(th) * math.sin(ph), sy, math.sin(th) * math.cos(ph))
            p = (h.width(sy) * d[0], h.ry * sy, h.depth(sy) * d[2])
            idx[(a, b)] = mesh.add(tuple(0.997 * v for v in p))
    for a in range(nu):
        for b in range(nv):
            th = math.pi * (a + 0.5) / nu
            ph = 2 * math.pi * (b + 0.5) / nv
            d = (math.sin(th) * math.sin(ph), math.cos(th), math.sin(th) * math.cos(ph))
            if not shell_point_ok(d):
                continue
            q = [idx[(a, b)], idx[(a, (b + 1) % nv)], idx[(a + 1, (b + 1) % nv)], idx[(a + 1, b)]]
            for t in ((0, 1, 2), (0, 2, 3)):
                tri = (q[t[0]], q[t[1]], q[t[2]])
                if len({mesh.pos[k] for k in tri}) < 3:
                    continue
                mesh.tri("skin", *tri, toward=d)

    # Hair: a shell 1.06 x the head over the top and back, down to a hairline.
    def hair(d):
        line = h.hair_back + (h.hair_front - h.hair_back) * smoothstep(-0.3, 0.6, d[2])
        return "hair" if d[1] > line else None

    nu2, nv2 = 32, 48
    hidx = {}
    for a in range(nu2 + 1):
        th = math.pi * a / nu2
        for b in range(nv2):
            ph = 2 * math.pi * b / nv2
            sy = math.cos(th)
            d = (math.sin(th) * math.sin(ph), sy, math.sin(th) * math.cos(ph))
            hidx[(a, b)] = mesh.add((1.06 * h.width(sy) * d[0] + 0.0, h.ry * (1.04 * sy + 0.02),
                                     1.06 * h.depth(sy) * d[2] - 1.5))
    for a in range(nu2):
        for b in range(nv2):
            th = math.pi * (a + 0.5) / nu2
            ph = 2 * math.pi * (b + 0.5) / nv2
            d = (math.sin(th) * math.sin(ph), math.cos(th), math.sin(th) * math.cos(ph))
            if hair(d) is None:
                continue
            q = [hidx[(a, b)], hidx[(a, (b + 1) % nv2)], hidx[(a + 1, (b + 1) % nv2)], hidx[(a + 1, b)]]
            for t in ((0, 1, 2), (0, 2, 3)):
                tri = (q[t[0]], q[t[1]], q[t[2]])
                if len({mesh.pos[k] for k in tri}) < 3:
                    continue
                mesh.tri("hair", *tri, toward=d)
    for c, r in h.hair_extra:
        ellipsoid(mesh, c, r, 12, 20, lambda d: "hair")

    # Ears.
    for s in (-1, 1):
        sy = h.ear_y / h.ry
        c = (s * (h.width(sy) * math.sqrt(1 - sy * sy) - h.ear_r[0] * 0.4), h.ear_y, h.ear_z)
        ellipsoid(mesh, c, h.ear_r, 10, 16, lambda d: "skin")

    # Eye sockets, eyeballs, the mouth's inside and the upper teeth.
    for s in (-1, 1):
        ex = s * h.eye_x
        dish(h, mesh, ex, h.eye_y, h.eye_ax + 3, h.eye_ay + 3, h.socket_depth, "socket")
        R = h.eyeball_r
        c = (ex, h.eye_y, h.face_z(ex, h.eye_y) - R + h.eye_protrude)

        eyeball(mesh, c, R, h.pupil_angle, h.iris_angle)
        if h.highlight:
            hc = (c[0] + 0.35 * R * math.sin(h.iris_angle), c[1] + 0.35 * R * math.sin(h.iris_angle),
                  c[2] + R * 0.985)
            ellipsoid(mesh, hc, (R * 0.09, R * 0.09, R * 0.03), 6, 10, lambda d: "sclera")
    dish(h, mesh, 0, h.mouth_y - 5, h.mouth_w + 5, 15, 16, "mouth")
    tw = 0.75 * h.mouth_w
    tp = {}
    for a in range(9):
        for b in range(2):
            x = -tw + 2 * tw * a / 8
            y = h.mouth_y - 0.8 - h.teeth_h * b
            tp[(a, b)] = mesh.add((x, y, h.face_z(x, h.mouth_y) - 3.5 - 0.004 * x * x))
    for a in range(8):
        q = [tp[(a, 1)], tp[(a + 1, 1)], tp[(a + 1, 0)], tp[(a, 0)]]
        mesh.tri("teeth", q[0], q[1], q[2], (0, 0, 1))
        mesh.tri("teeth", q[0], q[2], q[3], (0, 0, 1))
    return mesh, markers


def normals(mesh):
    n = [[0.0, 0.0, 0.0] for _ in mesh.pos]
    for tris in mesh.tris.values():
        for a, b, c in tris:
            f = cross(sub(mesh.pos[b], mesh.pos[a]), sub(mesh.pos[c], mesh.pos[a]))
            for k in (a, b, c):
                for i in range(3):
                    n[k][i] += f[i]
    out = []
    for v in n:
        length = math.sqrt(dot(v, v)) or 1.0
        out.append((v[0] / length, v[1] / length, v[2] / length))
    return out


def write_glb(path, h, mesh, markers):
    """One primitive per material, each with its own vertices (those its triangles use)."""
    nrm = normals(mesh)
    bin_ = bytearray()
    views, accessors, primitives = [], [], []

    def add_accessor(data, component, type_, count, minmax=None):
        while len(bin_) % 4:
            bin_.append(0)
        views.append({"buffer": 0, "byteOffset": len(bin_), "byteLength": len(data)})
        bin_.extend(data)
        acc = {"bufferView": len(views) - 1, "componentType": component, "count": count, "type": type_}
        if minmax:
            acc["min"], acc["max"] = minmax
        accessors.append(acc)
        return len(accessors) - 1

    names = list(h.colours.keys())
    for mi, name in enumerate(names):
        tris = mesh.tris.get(name)
        if not tris:
            continue
        used = sorted({k for t in tris for k in t})
        local = {k: i for i, k in enumerate(used)}
        pts = [tuple(v / 1000 for v in mesh.pos[k]) for k in used]
        pos = b"".join(struct.pack("<3f", *p) for p in pts)
        nr = b"".join(struct.pack("<3f", *nrm[k]) for k in used)
        lo = [min(p[i] for p in pts) for i in range(3)]
        hi = [max(p[i] for p in pts) for i in range(3)]
        flat = [local[k] for t in tris for k in t]
        if len(used) < 65536:
            ind, comp = struct.pack("<%dH" % len(flat), *flat), 5123
        else:
            ind, comp = struct.pack("<%dI" % len(flat), *flat), 5125
        p = add_accessor(pos, 5126, "VEC3", len(used), ([round(v, 6) for v in lo], [round(v, 6) for v in hi]))
        n = add_accessor(nr, 5126, "VEC3", len(used))
        i = add_accessor(ind, comp, "SCALAR", len(flat))
        primitives.append({"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": mi})

    materials = [{"name": name,
                  "pbrMetallicRoughness": {"baseColorFactor": [round(c ** 2.2, 6) for c in h.colours[name]] + [1.0],
                                           "metallicFactor": 0.0, "roughnessFactor": 0.8}}
                 for name in names]
    nodes = [{"name": "head", "mesh": 0}]
    for f in FEATURES:
        nodes.append({"name": f, "translation": [round(v / 1000, 6) for v in markers[f]]})
    doc = {
        "asset": {"version": "2.0", "generator": "avatar-mirror tools/make_avatars.py",
                  "copyright": "the avatar-mirror developers (assets/avatars/README.md)"},
        "scene": 0,
        "scenes": [{"name": h.name, "nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "meshes": [{"name": h.name, "primitives": primitives}],
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(bin_)}],
    }
    text = json.dumps(doc, separators=(",", ":"), sort_keys=True).encode()
    while len(text) % 4:
        text += b" "
    while len(bin_) % 4:
        bin_.append(0)
    total = 12 + 8 + len(text) + 8 + len(bin_)
    with open(path, "wb") as f:
        f.write(struct.pack("<4sII", b"glTF", 2, total))
        f.write(struct.pack("<I4s", len(text), b"JSON") + text)
        f.write(struct.pack("<I4s", len(bin_), b"BIN\0") + bytes(bin_))
    return total


def brow_band_fn(h):
    def band(x, y):
        for s in (-1, 1):
            u = (x - s * h.eye_x) / (h.brow_dx + 3)
            v = (y - h.brow_y - h.brow_arch * (1 - u * u)) / h.brow_t
            if u * u + v * v < 1:
                return True
        return False
    return band


MANNEQUIN = Head(
    name="mannequin", rx=76, ry=105, rz=92, taper=0.28, face_rim=0.5,
    eye_x=32.5, eye_y=17.5, eye_ax=15, eye_ay=5, eyeball_r=12, eye_protrude=-2.0, socket_depth=10,
    iris_angle=0.55, pupil_angle=0.25, highlight=False,
    brow_y=32.5, brow_dx=15, brow_h=3, brow_t=2.6, brow_arch=2.0,
    nose_y=-10, nose_h=18, nose_r=8, nose_ridge=True, cheek_y=-10, cheek_h=3,
    mouth_y=-40, mouth_w=25, lip_h=5.5, teeth_h=5,
    hair_front=0.52, hair_back=-0.45, hair_extra=[],
    ear_y=5, ear_z=-8, ear_r=(7, 27, 13),
    colours={"skin": (0.80, 0.56, 0.42), "lips": (0.62, 0.27, 0.24), "brows": (0.22, 0.13, 0.08),
             "hair": (0.16, 0.10, 0.06), "sclera": (0.92, 0.92, 0.88), "iris": (0.28, 0.18, 0.09),
             "pupil": (0.02, 0.02, 0.02), "mouth": (0.16, 0.04, 0.04), "teeth": (0.90, 0.88, 0.82),
             "socket": (0.16, 0.04, 0.04)},
)

CARTOON = Head(
    name="cartoon", rx=88, ry=92, rz=86, taper=0.12, face_rim=0.45,
    eye_x=37.5, eye_y=12.5, eye_ax=17.5, eye_ay=15, eyeball_r=28, eye_protrude=-2.0, socket_depth=22,
    iris_angle=0.40, pupil_angle=0.20, highlight=True,
    brow_y=35, brow_dx=12.5, brow_h=1, brow_t=2.4, brow_arch=2.5,
    nose_y=-20, nose_h=6, nose_r=6, nose_ridge=False, cheek_y=-22, cheek_h=4,
    mouth_y=-37.5, mouth_w=10, lip_h=3.5, teeth_h=3,
    hair_front=0.6, hair_back=-0.35,
    hair_extra=[((0, 92, 20), (26, 18, 30)), ((-14, 86, 30), (16, 12, 18))],
    ear_y=0, ear_z=-5, ear_r=(9, 16, 14),
    colours={"skin": (0.95, 0.66, 0.50), "lips": (0.78, 0.33, 0.33), "brows": (0.25, 0.12, 0.10),
             "hair": (0.28, 0.13, 0.30), "sclera": (0.97, 0.97, 0.97), "iris": (0.10, 0.36, 0.55),
             "pupil": (0.01, 0.01, 0.03), "mouth": (0.30, 0.06, 0.08), "teeth": (0.96, 0.96, 0.94),
             "socket": (0.30, 0.06, 0.08)},
)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "assets", "avatars")
    os.makedirs(out, exist_ok=True)
    for h in (MANNEQUIN, CARTOON):
        h.brow_band = brow_band_fn(h)
        mesh, markers = build(h)
        path = os.path.join(out, h.name + ".glb")
        size = write_glb(path, h, mesh, markers)
        print("%s: %d vertices, %d triangles, %d bytes" % (
            path, len(mesh.pos), sum(len(t) for t in mesh.tris.values()), size))


if __name__ == "__main__":
    main()
