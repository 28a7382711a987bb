"""Write vblock.stl: a 40 x 15 x 10 mm block with a V-entry slot (8.4 mm wide, 9 mm deep), in mm."""
import numpy as np

profile = np.array([(-20, -15), (20, -15), (20, 0), (6, 0), (4.2, -3), (4.2, -9),
                    (-4.2, -9), (-4.2, -3), (-6, 0), (-20, 0)], float)  # counter-clockwise

def ears(poly):
    idx = list(range(len(poly)))
    tris = []
    def inside(p, a, b, c):
        d = lambda u, v, w: (u[0]-w[0])*(v[1]-w[1]) - (v[0]-w[0])*(u[1]-w[1])
        s = [d(p, a, b), d(p, b, c), d(p, c, a)]
        return all(x > 0 for x in s) or all(x < 0 for x in s)
    while len(idx) > 3:
        for k in range(len(idx)):
            i, j, l = idx[k-1], idx[k], idx[(k+1) % len(idx)]
            a, b, c = poly[i], poly[j], poly[l]
            cross = (b[0]-a[0])*(c[1]-a[1]) - (b[1]-a[1])*(c[0]-a[0])
            if cross <= 0:
                continue
            if any(inside(poly[m], a, b, c) for m in idx if m not in (i, j, l)):
                continue
            tris.append((i, j, l)); idx.pop(k); break
    tris.append(tuple(idx))
    return tris

n = len(profile)
lo = np.c_[profile, np.full(n, -5.0)]
hi = np.c_[profile, np.full(n, 5.0)]
V = np.vstack([lo, hi])
F = []
for (i, j, k) in ears(profile):
    F.append((i, k, j))            # bottom cap, normal -z
    F.append((i + n, j + n, k + n))  # top cap, normal +z
for i in range(n):
    j = (i + 1) % n
    F += [(i, j, j + n), (i, j + n, i + n)]
F = np.array(F)

def write_stl(path, V, F):
    with open(path, "w") as f:
        f.write("solid vblock\n")
        for t in F:
            a, b, c = V[t]
            nrm = np.cross(b - a, c - a); nrm /= np.linalg.norm(nrm)
            f.write(f" facet normal {nrm[0]:.6g} {nrm[1]:.6g} {nrm[2]:.6g}\n  outer loop\n")
            for p in (a, b, c):
                f.write(f"   vertex {p[0]:.6g} {p[1]:.6g} {p[2]:.6g}\n")
            f.write("  endloop\n endfacet\n")
        f.write("endsolid vblock\n")

write_stl("vblock.stl", V, F)
print(len(V), "vertices", len(F), "triangles")
