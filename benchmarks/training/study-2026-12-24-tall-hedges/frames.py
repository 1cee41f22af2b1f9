"""Per-frame Abs Rel of the nine real frames for each score folder given (globs): python frames.py DIR..."""
import json,glob,sys
def show(d):
    f=json.load(open(d+'/real/figures.json'))['object']['model']
    pf=f['per_frame']
    ah=f['breakdown']['horizon']['above the horizon']['abs_rel']
    print('%-22s pooled %.3f  f3 %.3f  f2 %.3f  above %.3f  | '%(d.split('/')[-1], f['pooled']['abs_rel'], pf['000003']['metric']['abs_rel'], pf['000002']['metric']['abs_rel'], ah) + ' '.join('%.3f'%pf[k]['metric']['abs_rel'] for k in sorted(pf)))
for pat in sys.argv[1:]:
    for d in sorted(glob.glob(pat)): show(d)
