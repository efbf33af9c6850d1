"""Persistence of one frame of a suspension run: its frictional contact network.

    python apps/python/examples/suspension_frame.py RUN [--frame K] [--plot frame.png]

RUN is a folder written by `suspension run` (or its `frames` subfolder). The frame's
interactions are read with pandas.read_parquet (needs pyarrow) from RUN/frames/interactions,
whose columns are those of apps/suspension/src/frames_io.rs: frame, strain, stress, i, j, kind,
sliding, fn_total, fn_spring, ft, sx, sy, sz. The frictional contacts become edges i — j of
weight F = fn_total / stress with their lattice shifts (sx, sy[, sz]), as `study network` does,
and the network's persistence is computed under both conventions: open (contacts across the
box boundary cut, as the published studies did) and periodic (the quotient on the torus).
"""

import argparse
import pathlib
import sys

import numpy as np
import pandas as pd

import graph_persistence as gp


def frames_dir(run):
    run = pathlib.Path(run)
    return run if (run / "interactions").is_dir() else run / "frames"


def read_frame(run, frame):
    """The frame's interactions and its particle count and dimension."""
    frames = frames_dir(run)
    if frame is None:
        frame = int(pd.read_parquet(frames / "interactions", columns=["frame"])["frame"].max())
    where = [("frame", "==", frame)]
    interactions = pd.read_parquet(
        frames / "interactions",
        columns=["frame", "strain", "stress", "i", "j", "kind", "fn_total", "sx", "sy", "sz"],
        filters=where,
    )
    particles = pd.read_parquet(frames / "particles", columns=["frame", "dim", "i"], filters=where)
    if particles.empty:
        sys.exit(f"{frames}: no frame {frame}")
    return frame, interactions, len(particles), int(particles["dim"].iloc[0])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="a run folder (or its frames subfolder)")
    parser.add_argument("--frame", type=int, help="frame index in the run (default: the last)")
    parser.add_argument("--plot", help="write the diagrams and Betti curves to this image (needs matplotlib)")
    args = parser.parse_args()

    frame, interactions, particles, dim = read_frame(args.run, args.frame)
    contacts = interactions[interactions["kind"] == "frictional"]
    stress = contacts["stress"].to_numpy()
    if len(contacts) and not (np.isfinite(stress[0]) and stress[0] > 0):
        sys.exit(f"frame {frame}: stress {stress[0]} cannot normalise forces")
    edges = contacts[["i", "j"]].to_numpy()
    force = contacts["fn_total"].to_numpy() / stress  # F = fn_total / stress
    shifts = contacts[["sx", "sy", "sz"][:dim]].to_numpy()
    vertices = np.arange(particles)  # every particle, rattlers included

    strain = interactions["strain"].iloc[0] if len(interactions) else float("nan")
    print(f"frame {frame} (strain {strain:.4g}): {particles} particles in {dim}D, "
          f"{len(contacts)} frictional contacts, {int(np.any(shifts != 0, axis=1).sum())} across the boundary")
    results = {}
    for boundary in ("open", "periodic"):
        p = gp.persistence(edges, force, shifts=shifts, boundary=boundary, vertices=vertices)
        results[boundary] = p
        line = (f"  {boundary:8s} tau0 = {p.total_persistence(0):.4g}, tau1 = {p.total_persistence(1):.4g}, "
                f"beta0(F=1) = {p.betti(0, 1.0)}, beta1(F=1) = {p.betti(1, 1.0)}, "
                f"{len(p.diagram(1))} loops")
        if boundary == "periodic":
            line += f", {p.winding_loops} winding; spanning by rank {p.rank_thresholds.tolist()} (NaN: never)"
        print(line)

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        p = results["periodic"]
        fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4.2))
        for dim_, marker in ((0, "o"), (1, "^")):
            d = p.diagram(dim_, essential="end")  # essential classes drawn at the floor F = 0
            left.scatter(d[:, 0], d[:, 1], s=8, marker=marker, label=f"dimension {dim_}")
        top = float(force.max()) if len(force) else 1.0
        left.plot([0, top], [0, top], "k-", lw=0.5)
        left.set(xlabel="birth F", ylabel="death F", title=f"frame {frame}, periodic")
        left.legend()
        grid = gp.linear_grid(top, 0.0, 200)
        for dim_ in (0, 1):
            right.plot(grid, p.betti(dim_, grid), label=f"beta{dim_}")
        right.set(xlabel="threshold F (falling)", ylabel="Betti number")
        right.invert_xaxis()
        right.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
