"""Whether the low chest's given plane could be found from the surface itself.

The low chest contour is five vertices across the front of the chest, in a shallow V; the
plane fitted to them is set by a few millimetres of depth between the middle and the sides.
This script places each body's five points (at rest, truth/NAME.rest-low.obj) where the
other 23 bodies put theirs (x as a fraction of the half shoulder width, y as a fraction of
crotch-to-nape), takes the surface's front-most depth there, and fits the plane. It prints,
per body, the angle (degrees) to the given plane, and beside it the angle of the mean of the
other 23 normals. Usage: python3 docs/analysis/chest_projection.py   (needs numpy)
"""
import json, numpy as np
from pathlib import Path
MH=Path(__file__).resolve().parents[2]/'../shared/data/makehuman'
ref=json.loads((MH/'reference-low.landmarks.json').read_text())
def load(p):
    v=[];f=[]
    for l in open(p):
        if l.startswith('v '): v.append([float(t) for t in l.split()[1:4]])
        elif l.startswith('f '):
            ids=[int(t.split('/')[0])-1 for t in l.split()[1:]]
            for k in range(1,len(ids)-1): f.append([ids[0],ids[k],ids[k+1]])
    return np.array(v),np.array(f)
lm={k:v['vertex'] for k,v in ref['landmarks'].items()}
ids=ref['contours']['chest']['vertices']
def normal(p): return np.linalg.svd(p-p.mean(0))[2][2]
def ang(a,b): return np.degrees(np.arccos(min(1,abs(a@b))))
B=[load(MH/f'truth/body_{i:03d}.rest-low.obj') for i in range(24)]
def frame(v):
    y0=v[lm['crotch'],1]; y1=v[lm['nape'],1]; xs=abs(v[lm['l_shoulder'],0]-v[lm['r_shoulder'],0])/2
    return y0,y1,xs
def front_z(v,f,x,y):
    a,b,c=v[f[:,0]],v[f[:,1]],v[f[:,2]]
    d=(b[:,1]-c[:,1])*(a[:,0]-c[:,0])+(c[:,0]-b[:,0])*(a[:,1]-c[:,1])
    ok=np.abs(d)>1e-12
    l1=((b[:,1]-c[:,1])*(x-c[:,0])+(c[:,0]-b[:,0])*(y-c[:,1]))/np.where(ok,d,1)
    l2=((c[:,1]-a[:,1])*(x-c[:,0])+(a[:,0]-c[:,0])*(y-c[:,1]))/np.where(ok,d,1)
    l3=1-l1-l2
    inside=ok&(l1>=-1e-9)&(l2>=-1e-9)&(l3>=-1e-9)
    z=l1*a[:,2]+l2*b[:,2]+l3*c[:,2]
    return z[inside].max() if inside.any() else np.nan
# normalized coords of the points
N=[]
for v,f in B:
    y0,y1,xs=frame(v); p=v[ids]
    N.append(np.c_[p[:,0]/xs,(p[:,1]-y0)/(y1-y0)])
N=np.array(N)
worst=[];worstm=[]
for i,(v,f) in enumerate(B):
    pred=np.delete(N,i,0).mean(0)
    y0,y1,xs=frame(v)
    pts=np.array([[x*xs,y0+yy*(y1-y0),0] for x,yy in pred])
    for k in range(5): pts[k,2]=front_z(v,f,pts[k,0],pts[k,1])
    g=normal(v[ids]); e=ang(normal(pts),g)
    nm=np.array([normal(B[j][0][ids]) for j in range(24) if j!=i]); nm=nm*np.sign(nm[:,2:3]); m=nm.mean(0); m/=np.linalg.norm(m)
    worst.append(e); worstm.append(ang(m,g))
    print(i, round(e,1), round(worstm[-1],1))
print('max proj',max(worst),'max mean',max(worstm))
