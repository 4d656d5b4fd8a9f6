# Writes a .3ds file whose keyframer holds a chain of N object nodes, each
# the parent of the next and each with one scale key (S, S, S); the last one
# drives mesh "m".  Before commit c6893f5, N=21, S=1e15 overflowed the
# composed matrix to inf and mx_mul turned inf*0 into NaN in pose->object.
# Usage: python3 gen_chain.py N S out.3ds   (21 1e15 gave
# crafted-nan-object-scale-chain21.3ds)
import struct, sys
def chunk(cid, body): return struct.pack('<HI', cid, 6 + len(body)) + body
N = int(sys.argv[1]); S = float(sys.argv[2]); out = sys.argv[3]
verts = [(0,0,0),(1,0,0),(0,1,0)]
vb = struct.pack('<H', 3) + b''.join(struct.pack('<3f', *v) for v in verts)
fb = struct.pack('<H', 1) + struct.pack('<4H', 0, 1, 2, 0)
mesh = chunk(0x4100, chunk(0x4110, vb) + chunk(0x4120, fb))
mdata = chunk(0x3D3D, chunk(0x4000, b'm\0' + mesh))
def track(cid, vals):
    return chunk(cid, struct.pack('<H8xI', 0, 1) + struct.pack('<IH', 0, 0) + struct.pack('<3f', *vals))
nodes = b''
for i in range(N):
    name = b'm' if i == N - 1 else b'$$$DUMMY'
    parent = 0xFFFF if i == 0 else i - 1
    nodes += chunk(0xB002, chunk(0xB030, struct.pack('<H', i)) +
                   chunk(0xB010, name + b'\0' + struct.pack('<HHH', 0, 0, parent)) +
                   track(0xB022, (S, S, S)))
kf = chunk(0xB000, chunk(0xB00A, struct.pack('<H', 5) + b'x\0' + struct.pack('<I', 100)) + nodes)
open(out, 'wb').write(chunk(0x4D4D, mdata + kf))
