import sys, os
sys.path.insert(0, '/tmp/c3why')
from diag import *
oid = int(sys.argv[1]); frames = [int(x) for x in sys.argv[2].split(',')]; cams = (1,) if len(sys.argv) < 4 else tuple(int(x) for x in sys.argv[3].split(','))
for f in frames:
    for c in cams:
        a = gtpano(c, f, oid)
        g, bg, held = f32(c, f, 'gray'), f32(c, f, 'bg'), f32(c, f, 'held')
        ha = np.array(Image.open(f'{D}/cam{c}/{f:06d}_heldage.png'))
        nst = np.zeros((H, W), int); k = 0; obj_still = np.zeros((H, W), int)
        while os.path.exists(f'{D}/cam{c}/{f:06d}_stackmv{k}.png'):
            mv = png(c, f, f'stackmv{k}'); sg = f32(c, f, f'stackg{k}')
            st = (~mv) & ~np.isnan(sg); nst += st
            if f - 1 - k >= 0: obj_still += st & gtpano(c, f - 1 - k, oid)
            k += 1
        src = np.where(nst >= 3, 'still', np.where((ha <= 24) & ~np.isnan(held), 'held', 'all'))
        d = np.abs(g - bg)
        print(f'f{f} c{c} |obj|={a.sum()} src still/held/all = {(src[a]=="still").sum()}/{(src[a]=="held").sum()}/{(src[a]=="all").sum()}  |cur-bg| med still {np.median(d[a & (src=="still")]) if (a & (src=="still")).any() else -1:.1f} held {np.median(d[a & (src=="held")]) if (a & (src=="held")).any() else -1:.1f} all {np.median(d[a & (src=="all")]) if (a & (src=="all")).any() else -1:.1f}; obj-sample-still-used-in-median(px where >=1 still sample was the object) {(a & (obj_still>0) & (src=="still")).sum()}')
