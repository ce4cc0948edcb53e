"""Reads a PVD time series and its VTU files with a real reader (meshio) and prints what it found, one
item a line, for tests/io/test_vtk_writer.cpp to check:
    step <index> time <t> file <name> points <n> vertex_cells <m> time_value <t from the VTU>
    points <x y z of each point>
    field <name> <components> <values, point after point>
Floats are printed with repr(), which reads back to the same double. Run with Debian's /usr/bin/python3
(python3-meshio). The PVD is plain XML (meshio reads VTU, not PVD collections)."""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np


def flat(values):
    return " ".join(repr(v.item()) for v in np.asarray(values).reshape(-1))


def main(pvd):
    root = ET.parse(pvd).getroot()
    assert root.get("type") == "Collection", root.get("type")
    for index, dataset in enumerate(root.iter("DataSet")):
        name = dataset.get("file")
        mesh = meshio.read(Path(pvd).parent / name)
        vertices = sum(len(block.data) for block in mesh.cells if block.type == "vertex")
        others = sum(len(block.data) for block in mesh.cells if block.type != "vertex")
        assert others == 0, f"{others} cells that are not vertices"
        time_value = flat(mesh.field_data["TimeValue"]) if "TimeValue" in mesh.field_data else "none"
        print(f"step {index} time {repr(float(dataset.get('timestep')))} file {name} "
              f"points {len(mesh.points)} vertex_cells {vertices} time_value {time_value}")
        print("points", flat(mesh.points))
        for field, values in mesh.point_data.items():
            components = 1 if values.ndim == 1 else values.shape[1]
            print("field", field, components, flat(values))


if __name__ == "__main__":
    main(sys.argv[1])
