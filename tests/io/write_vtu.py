"""Writes the points of a CSV file (x,y,z header, one point a line) as VTU files with a real writer
(meshio), in the encodings tests/io/test_point_file.cpp reads back: OUT_DIR/meshio-zlib.vtu (inline
base64, zlib-compressed, UInt32 headers), meshio-zlib64.vtu (the same, UInt64 headers), meshio-raw.vtu
(inline base64, uncompressed) and meshio-ascii.vtu. Run with Debian's /usr/bin/python3 (python3-meshio)."""
import sys
from pathlib import Path

import meshio
import numpy as np


def main(csv, out):
    points = np.loadtxt(csv, delimiter=",", skiprows=1, dtype=np.float64).reshape(-1, 3)
    mesh = meshio.Mesh(points, [("vertex", np.arange(len(points)).reshape(-1, 1))])
    out = Path(out)
    meshio.vtu.write(out / "meshio-zlib.vtu", mesh, binary=True, compression="zlib")
    meshio.vtu.write(out / "meshio-zlib64.vtu", mesh, binary=True, compression="zlib", header_type="UInt64")
    meshio.vtu.write(out / "meshio-raw.vtu", mesh, binary=True, compression=None)
    meshio.vtu.write(out / "meshio-ascii.vtu", mesh, binary=False)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
