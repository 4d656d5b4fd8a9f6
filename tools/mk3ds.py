#!/usr/bin/env python3
"""mk3ds: write small 3D Studio (.3ds) scene files, and the project's demo scenes.

    python3 tools/mk3ds.py scenes [DIR]     write DIR/cornell, DIR/cornell_area, DIR/anim,
                                            DIR/demo, DIR/tf_move and DIR/tf_caustic
                                            (DIR defaults to scenes/)

Standard library only.  The chunk layout is the classic 3DS one: every chunk is
a u16 id and a u32 length that counts its own 6-byte header, then its data and
its sub-chunks; everything is little-endian.

What the module writes, and the one rule it keeps (doc/conventions.md,
"Geometry and time"):

* Meshes are described in object space together with their keyframer tracks.
  The keyframer's saved current time (0xB009) is frame 0 and the first key of
  every track is at frame 0, so the frame-0 pose is just the first keys.  The
  writer computes each mesh node's frame-0 matrix
      N(0) * T(-pivot),   N = N_parent * T(pos) * R(rot) * S(scale),
  stores it as the mesh's local matrix (0x4160) and stores the vertices
  transformed by it (world space at frame 0), as 3D Studio does.
* Rotation keys are given here as right-handed increments: (frame, axis, degrees)
  turns the object further by `degrees` counter-clockwise about `axis` (seen from
  the axis' tip).  The file stores them as 3D Studio does, angle in radians with
  the sign flipped: the reader composes q_k = q(axis_k, -angle_k) * q_(k-1).
* Faces are counter-clockwise seen from their front side (where the normal
  points).

Units are the file's: lengths in scene units (master scale 1), light power from
the renderer's `light_power` option (doc/conventions.md, "Lights and units").
"""
import math
import os
import struct
import sys

# ---------------------------------------------------------------------------
# chunks

def chunk(cid, data=b"", *children):
    """One chunk: id, length (header included), data, then sub-chunks."""
    body = data + b"".join(children)
    return struct.pack("<HI", cid, 6 + len(body)) + body


def u16(*v):
    return struct.pack("<%dH" % len(v), *v)


def u32(*v):
    return struct.pack("<%dI" % len(v), *v)


def f32(*v):
    return struct.pack("<%df" % len(v), *v)


def cstr(s):
    b = s.encode("ascii")
    assert b"\0" not in b
    return b + b"\0"


def as_f32(x):
    """x rounded to the nearest float32, as the file will hold it."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def color24(rgb):
    """COLOR_24 (0x0011) from components in [0, 1]."""
    return chunk(0x0011, bytes(max(0, min(255, int(round(c * 255)))) for c in rgb))


def color_f(rgb):
    return chunk(0x0010, f32(*rgb))


def percent(p):
    """INT_PERCENTAGE (0x0030)."""
    return chunk(0x0030, struct.pack("<h", int(round(p))))


# ---------------------------------------------------------------------------
# 4x4 matrices (row-major lists, column vectors) and quaternions (x, y, z, w)

def identity():
    return [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]


def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def translate(v):
    m = identity()
    for i in range(3):
        m[i][3] = v[i]
    return m


def scaling(s):
    m = identity()
    for i in range(3):
        m[i][i] = s[i]
    return m


def quat_axis_angle(axis, rad):
    l = math.sqrt(sum(c * c for c in axis))
    s = math.sin(0.5 * rad) / l
    return (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(0.5 * rad))


def quat_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def rotation(q):
    x, y, z, w = q
    m = identity()
    m[0][:3] = [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)]
    m[1][:3] = [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)]
    m[2][:3] = [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]
    return m


def rot(axis, degrees):
    """Matrix of a right-handed rotation by `degrees` about `axis`."""
    return rotation(quat_axis_angle(axis, math.radians(degrees)))


def turn(*rotations):
    """(axis, degrees) of the rotation that does rotations[0] first, then
    rotations[1], ...; each one (axis, degrees)."""
    q = (0.0, 0.0, 0.0, 1.0)
    for axis, deg in rotations:
        q = quat_mul(quat_axis_angle(axis, math.radians(deg)), q)
    s = math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2)
    return (q[0] / s, q[1] / s, q[2] / s), math.degrees(2 * math.atan2(s, q[3]))


def apply(m, p):
    return tuple(sum(m[i][k] * p[k] for k in range(3)) + m[i][3] for i in range(3))


def apply_dir(m, d):
    return tuple(sum(m[i][k] * d[k] for k in range(3)) for i in range(3))


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def normalize(v):
    l = math.sqrt(sum(c * c for c in v))
    return tuple(c / l for c in v)


# ---------------------------------------------------------------------------
# scene description

class Material:
    """A 3DS material.  Colours in [0, 1]; shininess, strength, transparency and
    reflection in percent.  reflection=None writes no reflection map (kr = 0)."""

    def __init__(self, name, diffuse, ambient=None, specular=(0, 0, 0), shininess=0,
                 shin_strength=0, transparency=0, two_sided=False, reflection=None,
                 texture=None, maps=(), self_illum=0):
        self.name = name
        self.self_illum = self_illum  # percent (0xA084)
        self.texture = texture  # file name of texture map 1 (0xA200), beside the .3ds
        # further maps: (chunk id, file name, amount percent), e.g. (0xA210,
        # "holes.png", 100) an opacity map, 0xA204 specular, 0xA230 bump
        self.maps = list(maps)
        self.diffuse = diffuse
        self.ambient = ambient if ambient is not None else diffuse
        self.specular = specular
        self.shininess = shininess
        self.shin_strength = shin_strength
        self.transparency = transparency
        self.two_sided = two_sided
        self.reflection = reflection

    def chunk(self):
        parts = [chunk(0xA000, cstr(self.name)),
                 chunk(0xA010, b"", color24(self.ambient)),
                 chunk(0xA020, b"", color24(self.diffuse)),
                 chunk(0xA030, b"", color24(self.specular)),
                 chunk(0xA040, b"", percent(self.shininess)),
                 chunk(0xA041, b"", percent(self.shin_strength)),
                 chunk(0xA050, b"", percent(self.transparency)),
                 chunk(0xA100, u16(3))]  # shading: Phong
        if self.two_sided:
            parts.append(chunk(0xA081))
        if self.self_illum:
            parts.append(chunk(0xA084, b"", percent(self.self_illum)))
        if self.reflection is not None:
            # an automatic reflection map: amount only, no bitmap
            parts.append(chunk(0xA220, b"", percent(self.reflection)))
        if self.texture is not None:
            parts.append(chunk(0xA200, b"", percent(100), chunk(0xA300, cstr(self.texture))))
        for cid, name, amount in self.maps:
            parts.append(chunk(cid, b"", percent(amount), chunk(0xA300, cstr(name))))
        return chunk(0xAFFF, b"", *parts)


class Node:
    """Keyframer tracks shared by meshes, cameras, targets and lights.
    pos/scl: [(frame, (x, y, z))]; rot: [(frame, axis, degrees)] increments."""

    def __init__(self, pos, rot=None, scl=None):
        self.pos = pos
        self.rot = rot if rot is not None else [(0, (0, 0, 1), 0.0)]
        self.scl = scl if scl is not None else [(0, (1, 1, 1))]
        for track in (self.pos, self.rot, self.scl):
            # the saved current time is frame 0: the frame-0 pose is the first key
            assert track and track[0][0] == 0, "every track starts with a key at frame 0"


class Mesh(Node):
    """A triangle mesh in object space.  faces: [(a, b, c)] counter-clockwise seen
    from the front; material: one name or one per face; smoothing: one group
    mask or one per face; parent: another Mesh (written before this one);
    uv: texture coordinates, one (u, v) per vertex (0x4140), or None."""

    def __init__(self, name, verts, faces, material, smoothing=0, pos=None, rot=None,
                 scl=None, pivot=(0, 0, 0), parent=None, uv=None):
        Node.__init__(self, pos if pos is not None else [(0, (0, 0, 0))], rot, scl)
        self.name = name
        self.uv = uv
        assert uv is None or len(uv) == len(verts)
        self.verts = verts
        self.faces = faces
        n = len(faces)
        self.materials = material if isinstance(material, list) else [material] * n
        self.smoothing = smoothing if isinstance(smoothing, list) else [smoothing] * n
        assert len(self.materials) == n and len(self.smoothing) == n
        assert len(verts) < 65536 and n < 65536
        self.pivot = pivot
        self.parent = parent

    def node_matrix(self):
        """N(0) = N_parent(0) * T(pos) * R(rot) * S(scale), from the values as
        the file stores them (float32)."""
        pos = [as_f32(c) for c in self.pos[0][1]]
        _, axis, deg = self.rot[0]
        angle = as_f32(-math.radians(deg))           # as stored
        q = quat_axis_angle([as_f32(c) for c in axis], -angle)  # q_0 = q(axis, -angle)
        scl = [as_f32(c) for c in self.scl[0][1]]
        m = mat_mul(translate(pos), mat_mul(rotation(q), scaling(scl)))
        return mat_mul(self.parent.node_matrix(), m) if self.parent else m

    def local_matrix(self):
        """M_local = N(0) * T(-pivot): object space -> the saved (frame-0) pose."""
        p = [as_f32(c) for c in self.pivot]
        return mat_mul(self.node_matrix(), translate([-c for c in p]))

    def world_normal(self, face):
        m = self.local_matrix()
        a, b, c = (apply(m, self.verts[i]) for i in self.faces[face])
        return normalize(cross(sub(b, a), sub(c, a)))

    def chunk(self):
        m = self.local_matrix()
        world = [apply(m, v) for v in self.verts]
        verts = chunk(0x4110, u16(len(world)) + b"".join(f32(*v) for v in world))
        groups = []
        for name in dict.fromkeys(self.materials):  # first-use order
            idx = [i for i, mn in enumerate(self.materials) if mn == name]
            groups.append(chunk(0x4130, cstr(name) + u16(len(idx)) + u16(*idx)))
        smooth = chunk(0x4150, u32(*self.smoothing))
        faces = chunk(0x4120, u16(len(self.faces)) +
                      b"".join(u16(a, b, c, 0x0007) for a, b, c in self.faces),
                      *(groups + [smooth]))
        # 0x4160: x, y, z axes then the origin, three floats each
        local = chunk(0x4160, f32(*[m[r][c] for c in range(4) for r in range(3)]))
        uv = [chunk(0x4140, u16(len(self.uv)) + b"".join(f32(u, v) for u, v in self.uv))] \
            if self.uv is not None else []
        return chunk(0x4000, cstr(self.name), chunk(0x4100, b"", verts, faces, *(uv + [local])))


class Camera:
    """A target camera.  pos/target: [(frame, (x, y, z))]; lens in mm; roll in
    degrees (a single value, written as a one-key roll track)."""

    def __init__(self, name, pos, target, lens=50.0, roll=0.0):
        self.name = name
        self.node = Node(pos)
        self.target = Node(target)
        self.lens = lens
        self.roll = roll

    def chunk(self):
        data = f32(*self.node.pos[0][1]) + f32(*self.target.pos[0][1]) + f32(self.roll, self.lens)
        return chunk(0x4000, cstr(self.name), chunk(0x4700, data))


class Omni:
    """An omni light: power = colour * multiplier * light_power (cfg)."""

    def __init__(self, name, pos, color=(1, 1, 1), multiplier=1.0):
        self.name = name
        self.node = Node(pos)
        self.color = color
        self.multiplier = multiplier

    def chunk(self, *extra):
        return chunk(0x4000, cstr(self.name),
                     chunk(0x4600, f32(*self.node.pos[0][1]), color_f(self.color),
                           chunk(0x465B, f32(self.multiplier)), *extra))


class Spot(Omni):
    """A spot light (0x4610 inside 0x4600): hotspot and falloff are full cone
    angles in degrees; its keyframer nodes are a spot (0xB007) with a
    position track and a target (0xB006)."""

    def __init__(self, name, pos, target, hotspot, falloff, color=(1, 1, 1), multiplier=1.0):
        Omni.__init__(self, name, pos, color, multiplier)
        self.target = Node(target)
        self.hotspot = hotspot
        self.falloff = falloff

    def chunk(self):
        return Omni.chunk(self, chunk(0x4610, f32(*self.target.pos[0][1]) +
                                      f32(self.hotspot, self.falloff)))


def track(cid, keys):
    """A keyframer track: flags, 8 zero bytes, key count, then per key its frame,
    key flags 0 (no tension, continuity, bias or ease follow) and the values.
    keys: [(frame, value, ...)], each value a number or a tuple."""
    out = [u16(0) + u32(0, 0) + u32(len(keys))]
    for k in keys:
        flat = []
        for v in k[1:]:
            flat.extend(v if isinstance(v, (tuple, list)) else [v])
        out.append(u32(k[0]) + u16(0) + f32(*flat))
    return chunk(cid, b"".join(out))


def rot_track(keys):
    # stored: angle (radians, sign flipped), then the axis
    return track(0xB021, [(f, -math.radians(deg), axis) for f, axis, deg in keys])


def node_header(node_id, name, parent_id):
    return (chunk(0xB030, u16(node_id)) +
            chunk(0xB010, cstr(name) + u16(0x4000, 0, parent_id)))


class Scene:
    def __init__(self, name, first=0, last=0):
        self.name = name          # keyframer header name (12 characters at most)
        self.first, self.last = first, last
        self.materials, self.meshes, self.cameras, self.lights = [], [], [], []

    def add(self, *things):
        for t in things:
            {Material: self.materials, Mesh: self.meshes, Camera: self.cameras,
             Omni: self.lights, Spot: self.lights}[type(t)].append(t)
        return things[0] if len(things) == 1 else things

    def mdata(self):
        parts = [chunk(0x3D3E, u32(3)), chunk(0x0100, f32(1.0))]
        parts += [m.chunk() for m in self.materials]
        parts += [o.chunk() for o in self.meshes + self.cameras + self.lights]
        return chunk(0x3D3D, b"", *parts)

    def kfdata(self):
        assert len(self.name) <= 12  # lib3ds 1.3 reads at most 12 characters
        parts = [chunk(0xB00A, u16(5) + cstr(self.name) + u32(self.last)),
                 chunk(0xB008, u32(self.first, self.last)),
                 chunk(0xB009, u32(0))]  # current time: frame 0 (ticks of 1/160 frame)
        ids = {}
        for m in self.meshes:
            assert m.parent is None or m.parent.name in ids, "parents are written first"
            ids[m.name] = len(ids)
            parent = ids[m.parent.name] if m.parent else 0xFFFF
            parts.append(chunk(0xB002, node_header(ids[m.name], m.name, parent),
                               chunk(0xB013, f32(*m.pivot)),
                               track(0xB020, m.pos), rot_track(m.rot),
                               track(0xB022, m.scl)))
        nid = len(ids)
        for c in self.cameras:
            parts.append(chunk(0xB003, node_header(nid, c.name, 0xFFFF),
                               track(0xB020, c.node.pos),
                               track(0xB023, [(0, 2400.0 / c.lens)]),
                               track(0xB024, [(0, c.roll)])))
            parts.append(chunk(0xB004, node_header(nid + 1, c.name, 0xFFFF),
                               track(0xB020, c.target.pos)))
            nid += 2
        for l in self.lights:
            if isinstance(l, Spot):
                parts.append(chunk(0xB007, node_header(nid, l.name, 0xFFFF),
                                   track(0xB020, l.node.pos)))
                parts.append(chunk(0xB006, node_header(nid + 1, l.name, 0xFFFF),
                                   track(0xB020, l.target.pos)))
                nid += 2
                continue
            parts.append(chunk(0xB005, node_header(nid, l.name, 0xFFFF),
                               track(0xB020, l.node.pos)))
            nid += 1
        return chunk(0xB000, b"", *parts)

    def data(self):
        return chunk(0x4D4D, b"", chunk(0x0002, u32(3)), self.mdata(), self.kfdata())

    def write(self, path):
        os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
        with open(path, "wb") as fp:
            fp.write(self.data())


# ---------------------------------------------------------------------------
# shapes, in object space, faces counter-clockwise seen from outside

def quad(w, h):
    """A w x h rectangle in the XY plane centred at the origin, facing +Z."""
    x, y = 0.5 * w, 0.5 * h
    return [(-x, -y, 0), (x, -y, 0), (x, y, 0), (-x, y, 0)], [(0, 1, 2), (0, 2, 3)]


def box(sx, sy, sz):
    """A box centred at the origin, faces pointing out."""
    x, y, z = 0.5 * sx, 0.5 * sy, 0.5 * sz
    v = [(-x, -y, -z), (x, -y, -z), (x, y, -z), (-x, y, -z),
         (-x, -y, z), (x, -y, z), (x, y, z), (-x, y, z)]
    sides = [(0, 3, 2, 1),  # bottom (-z)
             (4, 5, 6, 7),  # top (+z)
             (0, 1, 5, 4),  # front (-y)
             (1, 2, 6, 5),  # right (+x)
             (2, 3, 7, 6),  # back (+y)
             (3, 0, 4, 7)]  # left (-x)
    faces = []
    for a, b, c, d in sides:
        faces += [(a, b, c), (a, c, d)]
    return v, faces


def geosphere(radius, subdivisions):
    """An icosahedron subdivided `subdivisions` times, on a sphere of `radius`."""
    t = (1 + math.sqrt(5)) / 2
    v = [normalize(p) for p in [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0),
                                (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
                                (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11),
         (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
         (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
         (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(subdivisions):
        mid = {}

        def midpoint(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                mid[key] = len(v)
                v.append(normalize(tuple(0.5 * (p + q) for p, q in zip(v[a], v[b]))))
            return mid[key]

        nf = []
        for a, b, c in f:
            ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return [tuple(radius * c for c in p) for p in v], f


def quad_mesh(name, w, h, material, center, facing, **kw):
    """A w x h quad centred at `center` facing one of +x -x +y -y +z -z, placed by
    its node (translation and a rotation key), so its local matrix is not the
    identity."""
    turn = {"+z": ((1, 0, 0), 0), "-z": ((1, 0, 0), 180), "+x": ((0, 1, 0), 90),
            "-x": ((0, 1, 0), -90), "+y": ((1, 0, 0), -90), "-y": ((1, 0, 0), 90)}[facing]
    v, f = quad(w, h)
    m = Mesh(name, v, f, material, pos=[(0, center)], rot=[(0, turn[0], turn[1])], **kw)
    want = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0),
            "+z": (0, 0, 1), "-z": (0, 0, -1)}[facing]
    for i in range(len(f)):
        n = m.world_normal(i)
        assert sum(a * b for a, b in zip(n, want)) > 0.999, (name, n, want)
    return m


# ---------------------------------------------------------------------------
# the demo scenes

WHITE = (0.73, 0.73, 0.73)
RED = (0.63, 0.065, 0.05)
GREEN = (0.14, 0.45, 0.09)

CORNELL_3DE = """\
# {name}.3de: what the .3ds format cannot express (thesis sec. 4.2.1)
mat Mirror
kd 0 0 0
kr 1 1 1
mat Glass
kd 0 0 0
kt 1 1 1
ri 1.5
"""

# The area light: a 2.5 x 2.5 quad (A = 6.25) of exitance M = 80 W per unit
# area emits M * A = 500 W downward, half the 1000 W of the omni light of the
# other version (the part of it that goes down), so the two are comparable.
AREA_SIZE = 2.5
AREA_INTENSITY = 80


def cornell(area_light=False, name=None, mode="RM_DIRECT_LIGHT"):
    """Cornell-style box 0..10 on each axis, Z up, open towards the camera (-y).
    The .3de gives the walls' and the box's reflectances (linear, as physical
    data are): the .3ds holds them as 3D Studio colours, display-encoded."""
    name = name or ("cornell_area" if area_light else "cornell")
    s = Scene(name, 0, 0)
    s.add(Material("White", WHITE),
          Material("Red", RED),
          Material("Green", GREEN),
          Material("Box", WHITE, specular=(1, 1, 1), shininess=40, shin_strength=20),
          Material("Mirror", (0.05, 0.05, 0.05), specular=(1, 1, 1), shininess=90,
                   shin_strength=0, two_sided=True, reflection=100),
          Material("Glass", (0.9, 0.95, 1.0), specular=(1, 1, 1), shininess=90,
                   shin_strength=0, transparency=100))
    s.add(quad_mesh("Floor", 10, 10, "White", (5, 5, 0), "+z"),
          quad_mesh("Ceiling", 10, 10, "White", (5, 5, 10), "-z"),
          quad_mesh("BackWall", 10, 10, "White", (5, 10, 5), "-y"),
          quad_mesh("LeftWall", 10, 10, "Red", (0, 5, 5), "+x"),
          quad_mesh("RightWall", 10, 10, "Green", (10, 5, 5), "-x"))
    # tall box standing on the floor: pivot at its bottom centre, turned 20 deg
    v, f = box(3, 3, 6)
    s.add(Mesh("TallBox", v, f, "Box", pos=[(0, (3.3, 6.6, 0))],
               rot=[(0, (0, 0, 1), 20)], pivot=(0, 0, -3)))
    # mirror: a 4 x 5 quad at the back right: stood up to face -y, leaning
    # back by 10 degrees (x rotation 80), turned 25 degrees towards the room
    v, f = quad(4, 5)
    axis, deg = turn(((1, 0, 0), 80), ((0, 0, 1), -25))
    mirror = Mesh("Mirror", v, f, "Mirror", pos=[(0, (7.6, 8.6, 3.0))],
                  rot=[(0, axis, deg)])
    n = mirror.world_normal(0)
    assert n[1] < -0.8 and n[0] < 0 and n[2] > 0, n  # faces the camera, a little left, up
    s.add(mirror)
    v, f = geosphere(1.8, 2)
    s.add(Mesh("Sphere", v, f, "Glass", smoothing=1, pos=[(0, (6.3, 3.8, 1.8))]))
    if area_light:
        s.add(Material("Light", (1, 1, 1)))
        s.add(quad_mesh("AreaLight", AREA_SIZE, AREA_SIZE, "Light", (5, 5, 9.98), "-z"))
    else:
        s.add(Omni("Omni01", [(0, (5, 5, 9.0))], (1, 1, 1), 1.0))
    s.add(Camera("Camera01", [(0, (5, -12, 5))], [(0, (5, 5, 5))], lens=50))
    tde = CORNELL_3DE.format(name=name)
    for mat, kd in (("White", WHITE), ("Red", RED), ("Green", GREEN), ("Box", WHITE)):
        tde += "mat %s\nkd %g %g %g\n" % ((mat,) + kd)
    if area_light:
        tde += ("# faces of material Light emit %g W per unit area from their front\n"
                "lom Light 1 1 1 %g\n" % (AREA_INTENSITY, AREA_INTENSITY))
    cfg = ("# %s.cfg: overrides default.cfg (thesis sec. 4.2.2)\n"
           "render_mode %s\nres_x 256\nres_y 256\n" % (name, mode))
    return s, tde, cfg


def anim():
    """24 frames: a cube slides across a floor turning about Z, a ball parented to
    it, a camera flying along a path looking at the cube's start."""
    s = Scene("anim", 0, 23)
    s.add(Material("Floor", (0.7, 0.7, 0.7)),
          Material("CubeRed", (0.7, 0.15, 0.1), specular=(1, 1, 1), shininess=30,
                   shin_strength=30),
          Material("BallBlue", (0.1, 0.2, 0.7), specular=(1, 1, 1), shininess=50,
                   shin_strength=40))
    v, f = quad(20, 20)
    s.add(Mesh("Floor", v, f, "Floor"))
    v, f = box(2, 2, 2)
    cube = s.add(Mesh("Cube", v, f, "CubeRed",
                      pos=[(0, (-6, 0, 1)), (23, (6, 0, 1))],
                      rot=[(0, (0, 0, 1), 0), (8, (0, 0, 1), 60), (16, (0, 0, 1), 60),
                           (23, (0, 0, 1), 60)]))
    v, f = geosphere(0.5, 1)
    s.add(Mesh("Ball", v, f, "BallBlue", smoothing=1, parent=cube,
               pos=[(0, (1.2, 0, 1.9))], scl=[(0, (1, 1, 1)), (23, (1.5, 1.5, 1.5))]))
    s.add(Omni("Omni01", [(0, (0, -4, 12))], (1, 1, 1), 1.0))
    s.add(Camera("Camera01", [(0, (-10, -14, 6)), (12, (0, -17, 8)), (23, (10, -14, 6))],
                 [(0, (-6, 0, 1))], lens=35))
    cfg = ("# anim.cfg: overrides default.cfg (thesis sec. 4.2.2)\n"
           "# frames: the keyframer segment 0..23 (there is no .cfg option for the\n"
           "# range; ./r -f A:B picks a part)\n"
           "render_mode RM_DIRECT_LIGHT\nres_x 160\nres_y 120\n")
    return s, None, cfg


def tf_box(name, moving):
    """24 frames in the area-lit box, static camera, for temporal filtering:
    `move` slides the tall box across the floor (indirect light changes a
    little); `caustic` rolls a glass sphere across it (its caustic moves,
    as in the thesis' caustic_tf)."""
    s = Scene(name, 0, 23)
    s.add(Material("White", WHITE), Material("Red", RED), Material("Green", GREEN),
          Material("Light", (1, 1, 1)))
    s.add(quad_mesh("Floor", 10, 10, "White", (5, 5, 0), "+z"),
          quad_mesh("Ceiling", 10, 10, "White", (5, 5, 10), "-z"),
          quad_mesh("BackWall", 10, 10, "White", (5, 10, 5), "-y"),
          quad_mesh("LeftWall", 10, 10, "Red", (0, 5, 5), "+x"),
          quad_mesh("RightWall", 10, 10, "Green", (10, 5, 5), "-x"),
          quad_mesh("AreaLight", AREA_SIZE, AREA_SIZE, "Light", (5, 5, 9.98), "-z"))
    tde = "lom Light 1 1 1 %g\n" % AREA_INTENSITY
    if moving == "move":
        v, f = box(3, 3, 4)
        s.add(Mesh("Box", v, f, "White", pos=[(0, (2.5, 6.0, 0)), (23, (7.5, 6.0, 0))],
                   pivot=(0, 0, -2)))
    else:
        s.add(Material("Glass", (0.9, 0.95, 1.0), transparency=100))
        v, f = geosphere(1.5, 2)
        s.add(Mesh("Sphere", v, f, "Glass", smoothing=1,
                   pos=[(0, (2.5, 5.0, 1.5)), (23, (7.5, 5.0, 1.5))]))
        tde += "mat Glass\nkd 0 0 0\nkt 1 1 1\nri 1.5\n"
    s.add(Camera("Camera01", [(0, (5, -12, 5))], [(0, (5, 5, 4))], lens=50))
    cfg = ("# %s.cfg: photon maps over 24 frames, for temporal filtering\n"
           "render_mode RM_MONTE_CARLO_FAST\nres_x 128\nres_y 128\n" % name)
    return s, tde, cfg


def many_objects(name="many", rows=8, cols=5, sub=4, frames=4):
    """issue 28's big scene: the box lit by two area lights, with rows x
    cols geospheres of 20 * 4^sub triangles each (8 x 5 x 5120 = 204800,
    with the box 205k), every other one sliding 0.6 along y over the
    frames, so that a frame moves some objects and not others"""
    s = Scene(name, 0, frames - 1)
    s.add(Material("White", WHITE), Material("Red", RED), Material("Green", GREEN),
          Material("Light", (1, 1, 1)), Material("Ball", (0.5, 0.6, 0.7), specular=(1, 1, 1),
                                                 shininess=40, shin_strength=20))
    s.add(quad_mesh("Floor", 10, 10, "White", (5, 5, 0), "+z"),
          quad_mesh("Ceiling", 10, 10, "White", (5, 5, 10), "-z"),
          quad_mesh("BackWall", 10, 10, "White", (5, 10, 5), "-y"),
          quad_mesh("LeftWall", 10, 10, "Red", (0, 5, 5), "+x"),
          quad_mesh("RightWall", 10, 10, "Green", (10, 5, 5), "-x"),
          quad_mesh("AreaLight1", AREA_SIZE, AREA_SIZE, "Light", (3, 5, 9.98), "-z"),
          quad_mesh("AreaLight2", AREA_SIZE, AREA_SIZE, "Light", (7, 5, 9.98), "-z"))
    v, f = geosphere(0.45, sub)
    for i in range(rows * cols):
        x, y = 1.0 + 8.0 * (i % rows) / (rows - 1), 2.0 + 6.0 * (i // rows) / (cols - 1)
        z = 0.45 + 1.2 * (i % 3)
        pos = [(0, (x, y, z))] + ([(frames - 1, (x, y + 0.6, z))] if i % 2 and frames > 1
                                   else [])
        s.add(Mesh("Ball%d" % i, v, f, "Ball", smoothing=1, pos=pos))
    s.add(Camera("Camera01", [(0, (5, -12, 5))], [(0, (5, 5, 4))], lens=50))
    tde = "lom Light 1 1 1 %g\n" % AREA_INTENSITY
    cfg = ("# %s.cfg: issue 28's many-object scene\n"
           "render_mode RM_DIRECT_LIGHT\nres_x 256\nres_y 256\n" % name)
    return s, tde, cfg


def write_scenes(root="scenes"):
    # demo: what the README renders, global illumination, the area light's
    # soft shadows and the glass sphere's caustic in seconds
    for build in (lambda: cornell(False), lambda: cornell(True), anim,
                  lambda: cornell(True, "demo", "RM_MONTE_CARLO_FAST"),
                  lambda: tf_box("tf_move", "move"), lambda: tf_box("tf_caustic", "caustic")):
        scene, tde, cfg = build()
        base = os.path.join(root, scene.name, scene.name)
        scene.write(base + ".3ds")
        for ext, text in ((".3de", tde), (".cfg", cfg)):
            if text is not None:
                with open(base + ext, "w") as fp:
                    fp.write(text)
        print(base + ".3ds")


def main(argv):
    if len(argv) >= 2 and argv[1] == "scenes" and len(argv) <= 3:
        write_scenes(argv[2] if len(argv) == 3 else "scenes")
        return 0
    sys.stderr.write("usage: python3 tools/mk3ds.py scenes [DIR]\n")
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
