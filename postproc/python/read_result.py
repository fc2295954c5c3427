#!/usr/bin/env python3
"""Read a softjet result file with h5py and plot the body velocity.

Usage: python3 postproc/python/read_result.py RUN_DIR_or_result.h5 [OUT.png]

The layout is documented in docs/case-format.md ("Result file"): every time series shares /time,
every dataset carries a `units` attribute, the summary keys are attributes of /summary. This
script checks the ones it uses (so a layout change fails loudly in CI) and plots the velocity
with matplotlib if that is installed (Agg backend, no display needed); without matplotlib it
skips the plot and still succeeds.
"""
import os
import sys

import h5py
import numpy as np


def text(value):
    """h5py returns variable-length strings as str or bytes depending on version."""
    return value.decode() if isinstance(value, bytes) else str(value)


def locate(path):
    if os.path.isdir(path):
        for name in ("result.h5", "result.failed.h5"):
            candidate = os.path.join(path, name)
            if os.path.isfile(candidate):
                return candidate
        sys.exit(f"{path}: no result.h5 or result.failed.h5")
    return path


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    path = locate(argv[1])
    out_png = argv[2] if len(argv) > 2 else os.path.join(os.path.dirname(path), "velocity-python.png")
    with h5py.File(path, "r") as f:
        status = text(f.attrs["status"])
        model = text(f.attrs["model"])
        t = f["time"][:]
        u = f["body/velocity"][:]
        x = f["body/position"][:]
        assert text(f["time"].attrs["units"]) == "s", "the time axis is in seconds"
        assert text(f["body/velocity"].attrs["units"]) == "m/s", "velocity in m/s"
        assert text(f["body/position"].attrs["units"]) == "m", "position in m"
        assert t.ndim == 1 and t.shape == u.shape == x.shape, "time series share /time"
        assert np.all(np.diff(t) > 0), "time increases"
        summary = dict(f["summary"].attrs)
        mean_speed = float(summary["mean_speed_m_per_s"])
        if "wall" in f:
            nodes = f["wall/nodes"]
            assert nodes.shape[1:] == f["wall/reference_nodes"].shape, "snapshots match the reference"
            assert nodes.shape[0] == f["wall/snapshot_time"].shape[0]
    print(f"{path}: {model} model, {status}, {t.size} samples over {t[-1]:.3f} s")
    print(f"mean speed (summary) {1e3 * mean_speed:.2f} mm/s; final position {x[-1]:.4f} m")

    try:
        import matplotlib
    except ImportError:
        print("matplotlib is not installed: plot skipped")
        return 0
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3.5, 2.4), dpi=300)
    ax.plot(t, 1e3 * u, lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("velocity U (mm/s)")
    fig.tight_layout()
    fig.savefig(out_png)
    print(f"plot: {out_png}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
