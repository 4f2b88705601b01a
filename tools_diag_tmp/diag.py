import json, os, sys, numpy as np
from PIL import Image
S = os.environ.get('SPOOL') or '/tmp/p8render5/case3_two_people_taking_turns'
D = os.environ.get('DIAG') or '/tmp/c3why/diag'
W, H = 720, 154
STAGES = ['s0raw', 's1parallax', 's2shadow', 's3localillum', 's4clean', 's5ghost', 's6fused', 's7rescue', 's8static', 's9final']
ARMS = {21: 'armL', 23: 'armR'}
blocks = {c: np.fromfile(f'{D}/cam{c}/block_xy.i32', np.int32).reshape(H, W, 2) for c in (1, 3)}
_gt = {}
def gtpano(c, f, oid):
    key = (c, f)
    if key not in _gt:
        m = np.array(Image.open(f'{S}/masks/cam{c}/{f:06d}.png'))
        b = blocks[c]; x, y = b[..., 0], b[..., 1]
        ok = x >= 0
        acc = {}
        for o in (20, 21, 22, 23):
            cnt = np.zeros((H, W))
            for dy in range(4):
                for dx in range(4):
                    yy = np.clip(y + dy, 0, m.shape[0] - 1); xx = np.clip(x + dx, 0, m.shape[1] - 1)
                    cnt += (m[yy, xx] == o)
            acc[o] = (cnt >= 8) & ok
        _gt[key] = acc
    return _gt[key][oid]
def png(c, f, name):
    p = f'{D}/cam{c}/{f:06d}_{name}.png'
    return np.array(Image.open(p)) > 0 if os.path.exists(p) else None
def f32(c, f, name):
    p = f'{D}/cam{c}/{f:06d}_{name}.f32'
    return np.fromfile(p, np.float32).reshape(H, W) if os.path.exists(p) else None
gts = {int(p[:6]): json.load(open(f'{S}/gt/{p}')) for p in os.listdir(f'{S}/gt')}
def active(f, oid):
    for o in gts[f]['objects']:
        if o['id'] == oid: return o['moving']
    return False
def stage_counts(c, f, region):
    out = []; prev = 0; prevmask = None
    for s in STAGES:
        m = png(c, f, s)
        if m is None: m = prevmask if prevmask is not None else np.zeros((H, W), bool)
        out.append(int((m & region).sum())); prevmask = m
    return out
if __name__ == '__main__':
    for oid, nm in ARMS.items():
        print(f'== {nm} (id {oid}): per frame, cam: |arm_t| then survivors raw par shad lill clean ghost fused rescue static final ; revealed(arm_t-1 minus arm_t) raw/final; bg-in-arm stats')
        for f in range(2, 36):
            if not active(f, oid): continue
            for c in (1, 3):
                a = gtpano(c, f, oid); ap = gtpano(c, f - 1, oid)
                rev = ap & ~a
                sc = stage_counts(c, f, a)
                rv = stage_counts(c, f, rev)
                # background vs current in the arm: |cur-bg| median over arm pixels; and arm-t pixels still-labelled arm in stack samples
                g, bg = f32(c, f, 'gray'), f32(c, f, 'bg')
                d = np.abs(g - bg)[a] if g is not None else np.array([np.nan])
                # stack: entry k = frame f-1-k; count arm pixels of that frame stored as still
                still_arm = []
                for k in range(8):
                    mv = png(c, f, f'stackmv{k}')
                    if mv is None or f - 1 - k < 0: break
                    ak = gtpano(c, f - 1 - k, oid)
                    still_arm.append(int((ak & ~mv).sum()))
                print(f'f{f:2d} c{c} |a|={a.sum():3d} ' + ' '.join(f'{v:3d}' for v in sc) + f' | rev {rev.sum():3d}: {rv[0]:3d}->{rv[-1]:3d} | |cur-bg| med {np.median(d):5.1f} | arm-still-in-stack {still_arm}')
