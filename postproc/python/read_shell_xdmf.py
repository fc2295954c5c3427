#!/usr/bin/env python3
"""Read a shell run's result.xdmf with meshio, as ParaView users' scripts do, and check it.

Usage: python3 postproc/python/read_shell_xdmf.py RUN_DIR_or_result.xdmf

`softjet run` of a shell case (model = "shell") writes RUN/result.xdmf next to RUN/result.h5
(docs/case-format.md, "The shell's result"): a temporal collection of the deformed mid-surface,
one grid per load level, the connectivity /shell/connectivity shared, every data item a whole
dataset (/shell/levels/<k>/...). This reads the mesh and every level with meshio's
TimeSeriesReader and checks the shapes, the times against the label series (/shell/contraction
or /shell/pressure) and the fields against the stacked datasets, so a layout meshio cannot read
fails loudly in CI.
"""
import os
import sys

import h5py
import meshio
import numpy as np


def main(path):
    xdmf = os.path.join(path, "result.xdmf") if os.path.isdir(path) else path
    h5 = os.path.splitext(xdmf)[0] + ".h5"
    with h5py.File(h5, "r") as f:
        reference = f["shell/reference_nodes"][:]
        quads = f["shell/connectivity"][:]
        label = "shell/contraction" if "contraction" in f["shell"] else "shell/pressure"
        times = f[label][:]
        displacement = f["shell/displacement"][:]
        stretch = f["shell/thickness_stretch"][:]
        nodes = f["shell/nodes"][:]
    n, e = reference.shape[0], quads.shape[0]
    with meshio.xdmf.TimeSeriesReader(xdmf) as reader:
        points, cells = reader.read_points_cells()
        assert points.shape == (n, 3), points.shape
        assert np.array_equal(points, nodes[0]), "first level's points are /shell/nodes[0]"
        assert [c.type for c in cells] == ["quad"], [c.type for c in cells]
        assert np.array_equal(cells[0].data, quads)
        assert reader.num_steps == len(times), (reader.num_steps, len(times))
        for k in range(reader.num_steps):
            t, point_data, cell_data = reader.read_data(k)
            assert abs(t - times[k]) <= 1e-12 * max(1.0, abs(times[k])), (k, t, times[k])
            assert np.array_equal(point_data["displacement"], displacement[k])
            assert point_data["director"].shape == (n, 3)
            assert np.array_equal(cell_data["thickness_stretch"][0], stretch[k, :, 0])
    print(f"{xdmf}: meshio read {reader.num_steps} levels of {n} nodes, {e} quadrilaterals")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
