# Regression inputs of issue 15 (hostile input, found by hand), written
# with the layout of gen_chain.py: one triangle mesh "m" and a keyframer.
#   python3 gen_faults.py segment out.3ds   the segment INT_MIN..INT_MAX
#       (crafted-segment-int-limits.3ds: `for (f = a; f <= last; f++)`
#       never ended; the reader must give the segment as it is)
#   python3 gen_faults.py keys N out.3ds    N position keys in reverse
#       frame order (crafted-keys-reverse-4000.3ds; insertion sort was
#       quadratic, 100k keys took 30 s)
#   python3 gen_faults.py stray out.3ds     3 stray bytes at the end of the
#       object chunk (crafted-stray-bytes-object.3ds: warned twice)
import struct, sys
def chunk(cid, body): return struct.pack('<HI', cid, 6 + len(body)) + body
what, out = sys.argv[1], sys.argv[-1]
verts = [(0,0,0),(1,0,0),(0,1,0)]
vb = struct.pack('<H', 3) + b''.join(struct.pack('<3f', *v) for v in verts)
fb = struct.pack('<H', 1) + struct.pack('<4H', 0, 1, 2, 0)
mesh = chunk(0x4100, chunk(0x4110, vb) + chunk(0x4120, fb))
obj = b'm\0' + mesh + (b'\0\0\0' if what == 'stray' else b'')
mdata = chunk(0x3D3D, chunk(0x4000, obj))
first, last = (-2 ** 31, 2 ** 31 - 1) if what == 'segment' else (0, 100)
n = int(sys.argv[2]) if what == 'keys' else 1
keys = b''.join(struct.pack('<IH', f, 0) + struct.pack('<3f', f * 0.01, 0, 0)
                for f in reversed(range(n)))
track = chunk(0xB020, struct.pack('<H8xI', 0, n) + keys)
node = chunk(0xB002, chunk(0xB030, struct.pack('<H', 0)) +
             chunk(0xB010, b'm\0' + struct.pack('<HHH', 0, 0, 0xFFFF)) + track)
kf = chunk(0xB000, chunk(0xB008, struct.pack('<ii', first, last)) + node)
open(out, 'wb').write(chunk(0x4D4D, mdata + kf))
