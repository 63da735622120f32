# xdmf_paraview.py: opens XDMF sidecars in ParaView with one reader and prints what it loaded,
# comparing the last time step's arrays with the HDF5 file as h5py reads it.
# Run by test_xdmf under pvpython:  pvpython xdmf_paraview.py READER FILE.xmf [FILE.xmf ...]
# Prints one line per file:  READER FILE points N cells N times T arrays A NAME,NAME,... match M
# (M: how many arrays equal the HDF5 datasets bit for bit), and exits 0 when it got that far.
import os
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np
from paraview import servermanager
from paraview.simple import XDMFReader, Xdmf3ReaderS, Xdmf3ReaderT
from vtk.util.numpy_support import vtk_to_numpy

READERS = {
    "XDMFReader": lambda fn: XDMFReader(FileNames=[fn]),
    "Xdmf3ReaderS": lambda fn: Xdmf3ReaderS(FileName=[fn]),
    "Xdmf3ReaderT": lambda fn: Xdmf3ReaderT(FileName=[fn]),
}


def last_grid_items(xmf):
    """The (attribute name -> h5 path) of the sidecar's last grid, and the h5 file."""
    root = ET.parse(xmf).getroot()
    grids = [g for g in root.iter("Grid") if g.get("GridType") == "Uniform"]
    out, h5 = {}, None
    for a in grids[-1].findall("Attribute"):
        fn, ds = a.find("DataItem").text.strip().split(":")
        h5 = os.path.join(os.path.dirname(xmf), fn)
        out[a.get("Name")] = ds
    return out, h5


def main():
    name, files = sys.argv[1], sys.argv[2:]
    for xmf in files:
        r = READERS[name](xmf)
        r.UpdatePipelineInformation()
        times = list(r.TimestepValues) if r.TimestepValues else []
        r.UpdatePipeline(times[-1] if times else 0.0)
        d = servermanager.Fetch(r)
        if d.IsA("vtkMultiBlockDataSet"):
            d = d.GetBlock(0)
        pd = d.GetPointData()
        names = sorted(pd.GetArrayName(k) for k in range(pd.GetNumberOfArrays()))
        want, h5 = last_grid_items(xmf)
        match = 0
        with h5py.File(h5, "r") as f:
            for a, ds in want.items():
                arr = pd.GetArray(a)
                if arr is not None and np.array_equal(vtk_to_numpy(arr), f[ds][:]):
                    match += 1
            xy = f["lattice/xy"][:]
        pts = vtk_to_numpy(d.GetPoints().GetData())
        where = "same" if pts.shape[0] == xy.shape[0] and np.array_equal(pts[:, :2], xy) else "differ"
        print("%s %s points %d cells %d times %d arrays %d %s match %d positions %s" % (
            name, os.path.basename(xmf), d.GetNumberOfPoints(), d.GetNumberOfCells(), len(times),
            len(names), ",".join(names), match, where), flush=True)


main()
