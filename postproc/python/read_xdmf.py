#!/usr/bin/env python3
"""Read a run's wall.xdmf with meshio, as ParaView users' scripts do, and check what it holds.

Usage: python3 postproc/python/read_xdmf.py RUN_DIR_or_wall.xdmf

`softjet post RUN` writes RUN/wall.xdmf and RUN/wall-fields.h5 (docs/case-format.md): a
temporal collection of the wall outline, the connectivity written once, every data item a whole
HDF5 dataset. This reads the mesh and every step with meshio's TimeSeriesReader and checks the
shapes, the times against the result file's /wall/snapshot_time and the first step's points
against /wall/nodes, so a layout meshio cannot read fails loudly in CI.
"""
import os
import sys

import h5py
import meshio
import numpy as np


def main(path):
    xdmf = os.path.join(path, "wall.xdmf") if os.path.isdir(path) else path
    run_dir = os.path.dirname(os.path.abspath(xdmf))
    result = next(
        os.path.join(run_dir, name)
        for name in ("result.h5", "result.failed.h5")
        if os.path.isfile(os.path.join(run_dir, name))
    )
    with h5py.File(result, "r") as f:
        times = f["wall/snapshot_time"][:]
        nodes = f["wall/nodes"][:]
    with meshio.xdmf.TimeSeriesReader(xdmf) as reader:
        points, cells = reader.read_points_cells()
        n = nodes.shape[1]
        assert points.shape == (n, 2), points.shape
        assert np.array_equal(points, nodes[0]), "first step's points are /wall/nodes[0]"
        assert [c.type for c in cells] == ["line"], [c.type for c in cells]
        assert cells[0].data.shape == (n, 2), cells[0].data.shape
        assert reader.num_steps == len(times), (reader.num_steps, len(times))
        for k in range(reader.num_steps):
            t, point_data, _ = reader.read_data(k)
            assert abs(t - times[k]) < 1e-9, (k, t, times[k])
            assert point_data["displacement"].shape == (n, 3)
            assert point_data["radial_displacement"].shape == (n,)
            assert point_data["curvature"].shape == (n,)
    print(f"{xdmf}: meshio read {reader.num_steps} steps of {n} nodes, {n} segments")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
