#!/usr/bin/env python3
"""Writes a segfill bed CSV (id,x,y,z,vx,vy,vz,wx,wy,wz,d,material) as a
LAMMPS data file for atom_style sphere, one atom type, in SI units.

    bed_to_lammps_data.py BED.csv DENSITY OUT.data

The box is the yardstick's column, [0, 0.1 m] x [0, 0.1 m], up to 0.1 m
above the top of the bed; its walls are LAMMPS fixes at the same planes
(walls.in).
"""
import csv
import sys


def main():
    bed, density, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    width = 0.1  # m
    with open(bed, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{bed}: no particles")
    top = max(float(r["z"]) + float(r["d"]) for r in rows) + 0.1
    with open(out, "w") as f:
        f.write(f"segfill bed {bed}\n\n{len(rows)} atoms\n1 atom types\n\n")
        f.write(f"0 {width!r} xlo xhi\n0 {width!r} ylo yhi\n0 {top!r} zlo zhi\n\n")
        f.write("Atoms # sphere\n\n")
        for k, r in enumerate(rows, 1):
            f.write(f"{k} 1 {r['d']} {density!r} {r['x']} {r['y']} {r['z']}\n")
        f.write("\nVelocities\n\n")
        for k, r in enumerate(rows, 1):
            f.write(f"{k} {r['vx']} {r['vy']} {r['vz']} {r['wx']} {r['wy']} {r['wz']}\n")


if __name__ == "__main__":
    main()
