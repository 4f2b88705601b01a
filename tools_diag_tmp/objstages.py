import sys, os
sys.path.insert(0, '/tmp/c3why')
from diag import *
oid = int(sys.argv[1]); frames = [int(x) for x in sys.argv[2].split(',')]
for f in frames:
    for c in (1, 3):
        a = gtpano(c, f, oid)
        print(f'f{f} c{c} |obj|={a.sum()} ' + ' '.join(f'{STAGES[i][2:]}:{v}' for i, v in enumerate(stage_counts(c, f, a))))
