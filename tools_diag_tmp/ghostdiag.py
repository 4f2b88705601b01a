import sys, numpy as np
sys.path.insert(0, '/tmp/c3why')
from diag import *

def label8(m):
    lab = np.zeros(m.shape, int); n = 0
    ys, xs = np.nonzero(m)
    for y0, x0 in zip(ys, xs):
        if lab[y0, x0]: continue
        n += 1; st = [(y0, x0)]; lab[y0, x0] = n
        while st:
            y, x = st.pop()
            for dy in (-1, 0, 1):
                for dx in (-1, 0, 1):
                    yy, xx = y + dy, x + dx
                    if 0 <= yy < m.shape[0] and 0 <= xx < m.shape[1] and m[yy, xx] and not lab[yy, xx]:
                        lab[yy, xx] = n; st.append((yy, xx))
    return lab, n
def erode3(m):
    p = np.pad(m, 1, constant_values=True); out = np.ones_like(m)
    for dy in range(3):
        for dx in range(3): out &= p[dy:dy + m.shape[0], dx:dx + m.shape[1]]
    return out
def dilate3(m):
    p = np.pad(m, 1, constant_values=False); out = np.zeros_like(m)
    for dy in range(3):
        for dx in range(3): out |= p[dy:dy + m.shape[0], dx:dx + m.shape[1]]
    return out
def sobel(img):
    p = np.nan_to_num(np.pad(img, ((0, 0), (2, 2)), mode='wrap'), nan=0.0)
    p = np.pad(p, ((1, 1), (0, 0)), mode='edge')
    gx = (p[:-2, 2:] + 2 * p[1:-1, 2:] + p[2:, 2:] - p[:-2, :-2] - 2 * p[1:-1, :-2] - p[2:, :-2]) / 8
    gy = (p[2:, :-2] + 2 * p[2:, 1:-1] + p[2:, 2:] - p[:-2, :-2] - 2 * p[:-2, 1:-1] - p[:-2, 2:]) / 8
    return gx[:, 1:-1], gy[:, 1:-1]
def normals(region):
    r = region.astype(float)
    p = np.pad(r, ((1, 1), (0, 0)), constant_values=1.0)
    p = np.pad(p, ((0, 0), (1, 1)), mode='wrap')
    nx = (p[:-2, 2:] + 2 * p[1:-1, 2:] + p[2:, 2:]) - (p[:-2, :-2] + 2 * p[1:-1, :-2] + p[2:, :-2])
    ny = (p[2:, :-2] + 2 * p[2:, 1:-1] + p[2:, 2:]) - (p[:-2, :-2] + 2 * p[:-2, 1:-1] + p[:-2, 2:])
    return nx, ny
def proj(gx, gy, nx, ny):
    n = np.hypot(nx, ny); ns = np.where(n == 0, 1, n); m = np.hypot(gx, gy)
    ax = np.where(n == 0, m, (np.abs(gx) * np.abs(nx) + np.abs(gy) * np.abs(ny)) / ns)
    pr = np.where(n == 0, m, np.abs(gx * nx + gy * ny) / ns)
    return ax, pr
for oid in (21, 23):
    for f in range(3, 36):
        if not active(f, oid): continue
        for c in (1, 3):
            a = gtpano(c, f, oid); ap = gtpano(c, f - 1, oid)
            m4 = png(c, f, 's4clean'); m5 = png(c, f, 's5ghost')
            if m4 is None: continue
            lab, n = label8(m4)
            ks = set(np.unique(lab[a & m4])) - {0}
            g, bg = f32(c, f, 'gray'), f32(c, f, 'bg')
            ch = png(c, f, 'x_changed')
            cgx, cgy = sobel(g); bgx, bgy = sobel(bg)
            nx, ny = normals(m4)
            cax, cpr = proj(cgx, cgy, nx, ny); bax, bpr = proj(bgx, bgy, nx, ny)
            inner = erode3(m4)
            bnd = m4 & ~inner
            ad = dilate3(a)
            for k in ks:
                R = lab == k; B = bnd & R
                ghost = not (m5 is not None and (m5 & R).any())
                def s(sel): return f'cur ax {cax[sel].sum():6.0f} pr {cpr[sel].sum():6.0f} | bg ax {bax[sel].sum():6.0f} pr {bpr[sel].sum():6.0f}'
                print(f'{"L" if oid==21 else "R"} f{f:2d} c{c} region {R.sum():4d}px arm_t {int((R&a).sum()):3d} arm_t-1only {int((R&ap&~a).sum()):3d} other {int((R&~a&~ap).sum()):4d} changed {int((R&ch).sum()) if ch is not None else -1:4d} ghost={ghost}')
                print(f'      outline all ({B.sum():3d}): {s(B)}')
                print(f'      outline on arm_t ({(B&ad).sum():3d}): {s(B&ad)}')
                print(f'      outline off arm_t({(B&~ad).sum():3d}): {s(B&~ad)}')
