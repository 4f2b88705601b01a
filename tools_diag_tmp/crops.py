import sys, numpy as np
sys.path.insert(0, '/tmp/c3why')
from diag import *
from PIL import Image
def crop_for(oid, c):
    a = np.zeros((H, W), bool)
    for f in range(36): a |= gtpano(c, f, oid)
    ys, xs = np.nonzero(a)
    return max(0, ys.min() - 8), min(H, ys.max() + 9), xs.min() - 10, xs.max() + 11
def tile(img, s=6):
    return np.kron(img, np.ones((s, s)))
frames = [int(x) for x in sys.argv[2].split(',')]
oid = int(sys.argv[1]); c = int(sys.argv[3]) if len(sys.argv) > 3 else 1
y0, y1, x0, x1 = crop_for(oid, c)
rows = []
for f in frames:
    g = f32(c, f, 'gray'); bg = f32(c, f, 'bg')
    cols = []
    for im in (g, bg):
        cols.append(np.stack([np.nan_to_num(im[y0:y1, x0:x1])] * 3, -1))
    a = gtpano(c, f, oid)[y0:y1, x0:x1]; ap = gtpano(c, f - 1, oid)[y0:y1, x0:x1]
    gt = np.zeros(a.shape + (3,)); gt[..., 0] = a * 255; gt[..., 1] = ap * 255
    cols.append(gt)
    for st in ('s0raw', 's4clean', 's5ghost', 's9final'):
        m = png(c, f, st); m = np.zeros((H, W), bool) if m is None else m
        mm = np.stack([m[y0:y1, x0:x1] * 255.0] * 3, -1); mm[..., 0] = np.maximum(mm[..., 0], a * 120)
        cols.append(mm)
    ch = png(c, f, 'x_changed'); ch = np.zeros((H, W), bool) if ch is None else ch
    cols.append(np.stack([ch[y0:y1, x0:x1] * 255.0] * 3, -1))
    sep = np.full((y1 - y0, 2, 3), 128.0)
    row = np.concatenate(sum([[cc, sep] for cc in cols], []), 1)
    rows.append(row); rows.append(np.full((2, row.shape[1], 3), 128.0))
img = np.concatenate(rows, 0)
img = np.kron(img, np.ones((4, 4, 1)))
Image.fromarray(np.clip(img, 0, 255).astype(np.uint8)).save(sys.argv[4] if len(sys.argv) > 4 else '/tmp/c3why/crop.png')
print(y0, y1, x0, x1)
