#!/usr/bin/env python3
"""Force-scale investigation on the LF_DEM reference sample (read-only input).

For every frame of the sample runs: the frictional network (contact states 2, 3), weights
F = fn / (sigma * X) for several candidate conventions X, and
  * F_max             largest frictional normal contact force,
  * t_beta0peak       threshold at which beta0(t) peaks (beta0 = components of the graph of
                      edges with F >= t, counting only vertices touched by such an edge),
  * t_loop            highest threshold with a cycle (edges - vertices + components > 0).
beta0(t) is a step function; it is evaluated exactly by adding edges in decreasing F order
(union-find).  Its peak is also taken on the frame-averaged curve over a fixed grid.
Also checks, per frame, that the contact stress recomputed from the int_ file divided by
Lx*Lz (2D) reproduces the st_ file (i.e. which area the sample's version divides by).

Usage: python3 thresholds.py [runs_dir [min_strain [out.json]]]  (defaults: the sample,
0.5, results.json beside this script; every subfolder of runs_dir holding int_/par_ is a run)
"""
import glob
import json
import math
import os
import sys

SAMPLE = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../../suspension/tests/data")
MIN_STRAIN = float(sys.argv[2]) if len(sys.argv) > 2 else 0.5  # frames kept as "steady"
USE_TOTAL = os.environ.get("FORCE", "normal") == "total"  # weight by |f| instead of f_n
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                   sys.argv[3] if len(sys.argv) > 3 else "results.json")

# Candidate conventions: F_paper = fn / (sigma_project * X)  <=>  F_paper = F_project / X.
A_MAX, A_MIN = 1.4, 1.0
CANDIDATES_2D = {
    "area (Lx*Lz), literal": 1.0,
    "depth 2a (small diameter)": 1.0 / (2 * A_MIN),
    "depth 2*mean radius": 1.0 / (A_MIN + A_MAX),
    "depth 2a_max (largest diameter)": 1.0 / (2 * A_MAX),
    "depth (4/3)sum a^3/sum a^2": None,  # computed from the radii
}


def read_frames(path):
    """Yield (header dict, rows) per frame of an LF_DEM par_/int_ file."""
    meta, frames, cur_h, cur_rows = {}, [], None, None
    with open(path) as fh:
        for line in fh:
            s = line.strip()
            if not s:
                continue
            if s.startswith("#"):
                body = s[1:].strip()
                if " : " in body:  # frame header
                    k, v = body.split(" : ", 1)
                    if k == "cumulated strain":
                        if cur_h is not None:
                            frames.append((cur_h, cur_rows))
                        cur_h, cur_rows = {}, []
                    cur_h[k] = float(v)
                else:
                    parts = body.split()
                    if len(parts) == 2 and parts[0] in ("np", "VF", "Lx", "Ly", "Lz"):
                        meta[parts[0]] = float(parts[1])
                continue
            cur_rows.append([float(x) for x in s.split()])
    if cur_h is not None:
        frames.append((cur_h, cur_rows))
    return meta, frames


class DSU:
    def __init__(self):
        self.p = {}

    def find(self, x):
        p = self.p
        if x not in p:
            p[x] = x
            return x
        r = x
        while p[r] != r:
            r = p[r]
        while p[x] != r:
            p[x], x = r, p[x]
        return r

    def union(self, a, b):
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return False
        self.p[ra] = rb
        return True


SWEEP_TAU1 = [0.0]


def sweep(edges):
    """edges: list of (F, i, j). Returns beta0 steps [(t, beta0 for threshold t)], t_loop
    (highest t whose graph has a cycle) and t_loop_flag (highest t at which the clique (flag)
    complex has beta1 = E - V + C - T > 0, i.e. a loop not filled by triangles; valid when
    beta2 = 0, as for these networks)."""
    edges = sorted(edges, key=lambda e: -e[0])
    d = DSU()
    adj = {}
    touched, comps, t_loop, t_flag, steps = set(), 0, None, None, []
    nE = nT = 0
    k = 0
    while k < len(edges):
        t = edges[k][0]
        while k < len(edges) and edges[k][0] == t:
            _, i, j = edges[k]
            for v in (i, j):
                if v not in touched:
                    touched.add(v)
                    comps += 1
            if j in adj.get(i, ()):
                k += 1
                continue  # duplicate pair
            nT += len(adj.get(i, set()) & adj.get(j, set()))
            adj.setdefault(i, set()).add(j)
            adj.setdefault(j, set()).add(i)
            nE += 1
            if d.union(i, j):
                comps -= 1
            else:
                SWEEP_TAU1[0] += t  # bare-graph loop born at t, essential (floor 0)
                if t_loop is None:
                    t_loop = t
            k += 1
        if t_flag is None and nE - len(touched) + comps - nT > 0:
            t_flag = t
        steps.append((t, comps, nE - len(touched) + comps))
    return steps, t_loop, t_flag


def beta0_at(steps, t, which=1):
    """beta0 (which=1) or beta1 (which=2) of the graph with edges F >= t (steps sorted by
    decreasing threshold)."""
    b = 0
    for st in steps:
        if st[0] >= t:
            b = st[which]
        else:
            break
    return b


def analyse(run_dir):
    intf = glob.glob(os.path.join(run_dir, "int_*"))[0]
    parf = glob.glob(os.path.join(run_dir, "par_*"))[0]
    stf = glob.glob(os.path.join(run_dir, "st_*"))
    meta, iframes = read_frames(intf)
    _, pframes = read_frames(parf)
    twod = meta.get("Ly", 0) == 0
    Lx, Ly, Lz = meta["Lx"], meta["Ly"], meta["Lz"]
    vol = Lx * Lz if twod else Lx * Ly * Lz
    st = {}
    if stf:
        with open(stf[0]) as fh:
            for line in fh:
                if line.startswith("#") or not line.strip():
                    continue
                v = [float(x) for x in line.split()]
                st[round(v[1], 6)] = v
    out = []
    for (h, rows), (ph, prow) in zip(iframes, pframes):
        assert abs(h["cumulated strain"] - ph["cumulated strain"]) < 1e-9
        sigma = h["target stress"]
        rad = {int(r[0]): r[1] for r in prow}
        pos = {int(r[0]): (r[2], r[3], r[4]) for r in prow}
        radii = list(rad.values())
        edges_open, edges_all = [], []
        nfric = ncont = ncross = 0
        sxz_n = sxz_t = 0.0  # contact xz stress, normal and tangential parts (unnormalised)
        for r in rows:
            i, j, state = int(r[0]), int(r[1]), int(r[2])
            n = r[3:6]
            gap = r[6]
            fn = r[11]
            ft = r[12:15]
            if state >= 1:
                ncont += 1
                dist = (gap + 2) * (rad[i] + rad[j]) / 2
                # contact stress (tension positive): -sum r_ij (x) f_on_j, f_on_j = fn n + ft_j
                sxz_n += -dist * fn * n[0] * n[2]
                sxz_t += dist * 0.5 * (n[0] * ft[2] + n[2] * ft[0])
            if state < 2:
                continue
            nfric += 1
            pi, pj = pos[i], pos[j]
            L = (Lx, Ly, Lz)
            crosses = any(L[a] > 0 and abs(pj[a] - pi[a]) > L[a] / 2 for a in range(3))
            e = ((math.hypot(fn, math.sqrt(sum(x * x for x in ft))) if USE_TOTAL else fn)
                 / sigma, i, j)
            edges_all.append(e)
            if crosses:
                ncross += 1
            else:
                edges_open.append(e)
        rec = {
            "strain": h["cumulated strain"], "sigma": sigma, "contacts": ncont,
            "frictional": nfric, "crossing": ncross,
        }
        s = st.get(round(h["cumulated strain"], 6))
        if s is not None and ncont:
            # st_ columns: 10-15 contact stress (xx, xy, xz, yz, yy, zz), in critical-load
            # units, i.e. 6*pi times LF_DEM's internal F0/a^2 stress; col 12 = xz (0-based 11).
            for sign in (+1, -1):
                val = 6 * math.pi * (sxz_n + sign * sxz_t) / vol
                rec.setdefault("stress_check", []).append(
                    {"tangential_sign": sign, "recomputed_xz_over_area": val,
                     "st_file_contact_xz": s[11]})
        if nfric:
            for label, edges in (("open", edges_open), ("kept", edges_all)):
                SWEEP_TAU1[0] = 0.0
                steps, t_loop, t_flag = sweep(edges)
                bmax = max(st[1] for st in steps)
                # threshold of the peak: the range of t over which beta0 is maximal
                ts = [st[0] for st in steps if st[1] == bmax]
                rec[label] = {
                    "F_max": max(e[0] for e in edges) if edges else None,
                    "beta0_max": bmax,
                    "t_beta0peak_hi": max(ts), "t_beta0peak_lo": min(ts),
                    "t_loop": t_loop, "t_loop_flag": t_flag,
                    "tau1_per_N": SWEEP_TAU1[0] / len(rad),
                    "steps": steps,
                    "radii_depth": (4 / 3) * sum(a ** 3 for a in radii) / sum(a * a for a in radii),
                }
        out.append(rec)
    return {"dir": os.path.basename(run_dir), "twod": twod, "np": int(meta["np"]), "Lx": Lx, "Ly": Ly, "Lz": Lz,
            "VF": meta.get("VF"), "frames": out}


def group4(xs):
    g = [max(xs[k:k + 4]) for k in range(0, len(xs) - 3, 4)]
    return sum(g) / len(g) if g else None


def main():
    results = {}
    for d in sorted(glob.glob(os.path.join(SAMPLE, "*/"))):
        if not glob.glob(os.path.join(d, "int_*")):
            continue
        results[os.path.basename(d.rstrip("/"))] = analyse(d.rstrip("/"))
    # summaries over steady frames (strain >= 0.5) ------------------------------------------
    summary = {}
    for name, r in results.items():
        fr = [f for f in r["frames"] if f.get("open") and f["strain"] >= MIN_STRAIN - 1e-9]
        if not fr:
            continue
        for label in ("open", "kept"):
            grid = [k * 0.01 for k in range(0, 801)]
            avg = [sum(beta0_at(f[label]["steps"], t) for f in fr) / len(fr) for t in grid]
            kpk = max(range(len(grid)), key=lambda k: avg[k])
            avg1 = [sum(beta0_at(f[label]["steps"], t, 2) for f in fr) / len(fr) for t in grid]
            npart = len(fr) and results[name]["np"]
            def onset(level):
                ks = [k for k in range(len(grid)) if avg1[k] >= level]
                return grid[max(ks)] if ks else None
            med = lambda xs: sorted(xs)[len(xs) // 2] if len(xs) % 2 else \
                0.5 * (sorted(xs)[len(xs) // 2 - 1] + sorted(xs)[len(xs) // 2])
            summary[(name, label)] = {
                "frames": len(fr),
                "F_max_mean": sum(f[label]["F_max"] for f in fr) / len(fr),
                "F_max_max": max(f[label]["F_max"] for f in fr),
                "t_beta0peak_avgcurve": grid[kpk],
                # the plateau: thresholds where the averaged beta0 is >= 90 % of its maximum
                "t_beta0_90pc_lo": min(grid[k] for k in range(len(grid)) if avg[k] >= 0.9 * avg[kpk]),
                "t_beta0_90pc_hi": max(grid[k] for k in range(len(grid)) if avg[k] >= 0.9 * avg[kpk]),
                "beta0_avgcurve_max": avg[kpk],
                "t_beta0peak_median": med([0.5 * (f[label]["t_beta0peak_hi"] +
                                                 f[label]["t_beta0peak_lo"]) for f in fr]),
                # extreme-value proxy for a 4x larger system (the paper's N = 2000 from N = 500):
                # mean over disjoint groups of 4 frames of the group maximum
                "F_max_group4": group4([f[label]["F_max"] for f in fr]),
                "t_loop_group4": group4([f[label]["t_loop"] or 0 for f in fr]),
                "t_beta1_avg_ge_1": onset(1.0),
                "t_beta1_avg_ge_1pcN": onset(0.01 * npart),
                "t_loop_mean": sum(f[label]["t_loop"] or 0 for f in fr) / len(fr),
                "t_loop_max": max(f[label]["t_loop"] or 0 for f in fr),
                "t_flag_mean": sum(f[label]["t_loop_flag"] or 0 for f in fr) / len(fr),
                "t_flag_max": max(f[label]["t_loop_flag"] or 0 for f in fr),
                "twod": results[name]["twod"],
                "tau1_per_N_mean": sum(f[label]["tau1_per_N"] for f in fr) / len(fr),
                "depth_43": fr[0][label]["radii_depth"],
                "avg_curve": [(grid[k], avg[k]) for k in range(0, 801, 10)],
            }
    for f in results.values():
        for fr in f["frames"]:
            for label in ("open", "kept"):
                if label in fr:
                    fr[label].pop("steps")
    with open(OUT, "w") as fh:
        json.dump({"per_frame": results,
                   "summary": {f"{k[0]}|{k[1]}": v for k, v in summary.items()}}, fh, indent=1)
    # printed table -------------------------------------------------------------------------
    for name, r in results.items():
        print(f"== {name}")
        for f in r["frames"]:
            sc = f.get("stress_check")
            scs = ""
            if sc:
                scs = " st_check xz: " + ", ".join(
                    f"sign{c['tangential_sign']:+d}: {c['recomputed_xz_over_area']:.3f}"
                    for c in sc) + f" file {sc[0]['st_file_contact_xz']:.3f}"
            o = f.get("open")
            os_ = ""
            if o:
                os_ = (f" Fmax {o['F_max']:.3f} b0peak [{o['t_beta0peak_lo']:.3f},"
                       f"{o['t_beta0peak_hi']:.3f}] (b0={o['beta0_max']}) tloop {o['t_loop']}"
                       f" tflag {o['t_loop_flag']}")
            print(f" strain {f['strain']:.2f} cont {f['contacts']} fric {f['frictional']}"
                  f" cross {f['crossing']}{os_}{scs}")
    print()
    for (name, label), s in summary.items():
        print(name, label, {k: (round(v, 3) if isinstance(v, float) else v)
                            for k, v in s.items() if k != "avg_curve"})
        d43 = s["depth_43"]
        for cname, X in CANDIDATES_2D.items():
            if X is None:
                X = 1 / d43
            if not s["twod"] and X != 1.0:
                continue
            print(f"   {cname:36s} 1/X={1/X:5.3f}  Fmax(mean/max) "
                  f"{s['F_max_mean']/X:5.2f}/{s['F_max_max']/X:5.2f}  "
                  f"b0peak(avg curve/median) {s['t_beta0peak_avgcurve']/X:5.2f}/"
                  f"{s['t_beta0peak_median']/X:5.2f}  tloop(mean/max) "
                  f"{s['t_loop_mean']/X:5.2f}/{s['t_loop_max']/X:5.2f}  flag-loop(mean/max) "
                  f"{s['t_flag_mean']/X:5.2f}/{s['t_flag_max']/X:5.2f}  tau1/N "
                  f"{s['tau1_per_N_mean']/X:5.3f}  beta1avg>=1 / >=N/100 at "
                  f"{(s['t_beta1_avg_ge_1'] or 0)/X:5.2f} / {(s['t_beta1_avg_ge_1pcN'] or 0)/X:5.2f}"
                  f"  4-frame-max Fmax/tloop {(s['F_max_group4'] or 0)/X:5.2f}/"
                  f"{(s['t_loop_group4'] or 0)/X:5.2f}  b0>=90% on [{s['t_beta0_90pc_lo']/X:4.2f},"
                  f"{s['t_beta0_90pc_hi']/X:4.2f}]")


if __name__ == "__main__":
    main()
