# Writes a .3ds file holding one mesh: a fan of F smoothed triangles around
# vertex 0, each with a slightly different normal, so vertex 0 has valence F.
# tds_mesh_normals() before commit c6893f5 was cubic in the valence.
# Usage: python3 gen_fan.py F out.3ds   (F=1200 gave
# timeout-mesh-normals-cubic-fan1200.3ds)
import struct, sys, math
def chunk(cid, body): return struct.pack('<HI', cid, 6 + len(body)) + body
F = int(sys.argv[1]); out = sys.argv[2]
verts = [(0.0, 0.0, 0.0)] + [(math.cos(2*math.pi*k/(F+1)), math.sin(2*math.pi*k/(F+1)), 0.001*k) for k in range(F + 1)]
vb = struct.pack('<H', len(verts)) + b''.join(struct.pack('<3f', *v) for v in verts)
fb = struct.pack('<H', F) + b''.join(struct.pack('<4H', 0, k + 1, k + 2, 0) for k in range(F))
sm = chunk(0x4150, b''.join(struct.pack('<I', 1) for _ in range(F)))
mesh = chunk(0x4100, chunk(0x4110, vb) + chunk(0x4120, fb + sm))
obj = chunk(0x4000, b'fan\0' + mesh)
open(out, 'wb').write(chunk(0x4D4D, chunk(0x3D3D, obj)))
