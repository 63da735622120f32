# xdmf_paraview.py: opens XDMF sidecars in ParaView with one reader and prints what it loaded,
# comparing the last time step's arrays with the HDF5 file as h5py reads it.
# Run by test_xdmf under pvpython:  pvpython xdmf_paraview.py READER FILE.xmf [FILE.xmf ...]
# Prints one line per file:  READER FILE points N cells N times T arrays A NAME,NAME,... match M
# (M: how many arrays equal the HDF5 datasets bit for bit), and exits 0 when it got that far.
# For analysis.xmf the points, cells and arrays are summed over its grids (one per table with
# positions), NAME,... are the grids read, and the line ends "grids G of W attributes A" (the
# grids read and written, the attributes the sidecar names).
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


def grids_items(xmf):
    """analysis.xmf: (grid name -> (attribute name -> h5 path), h5 path of its xy_mm), h5."""
    root = ET.parse(xmf).getroot()
    out, h5 = {}, None
    for g in root.iter("Grid"):
        attrs = {}
        for a in g.findall("Attribute"):
            fn, ds = a.find("DataItem").text.strip().split(":")
            attrs[a.get("Name")] = ds
        fn, xy = g.find("Geometry").find("DataItem").text.strip().split(":")
        h5 = os.path.join(os.path.dirname(xmf), fn)
        out[g.get("Name")] = (attrs, xy)
    return out, h5


def blocks(d):
    """The leaf datasets of a (nested) multiblock with their names, in order."""
    from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet
    if not d.IsA("vtkMultiBlockDataSet"):
        return [(None, d)]
    out = []
    for k in range(d.GetNumberOfBlocks()):
        b = d.GetBlock(k)
        md = d.GetMetaData(k) if d.HasMetaData(k) else None
        nm = md.Get(vtkCompositeDataSet.NAME()) if md is not None and md.Has(vtkCompositeDataSet.NAME()) else None
        if b is None:
            continue
        if b.IsA("vtkMultiBlockDataSet"):
            out += blocks(b)
        elif b.IsA("vtkMultiPieceDataSet"):
            out += [(nm, b.GetPiece(q)) for q in range(b.GetNumberOfPieces()) if b.GetPiece(q) is not None]
        else:
            out.append((nm, b))
    return out


def analysis(name, xmf, r):
    """Every table grid of analysis.xmf: its rows as points at xy_mm, its columns as arrays."""
    r.UpdatePipeline()
    got = blocks(servermanager.Fetch(r))
    want, h5 = grids_items(xmf)
    order = list(want)
    pts = cells = arrays = match = 0
    names, same = [], True
    with h5py.File(h5, "r") as f:
        for k, (nm, d) in enumerate(got):
            g = nm if nm in want else (order[k] if k < len(order) else None)
            if g is None:
                same = False
                continue
            attrs, xy = want[g]
            names.append(g)
            pts += d.GetNumberOfPoints()
            cells += d.GetNumberOfCells()
            pd = d.GetPointData()
            arrays += pd.GetNumberOfArrays()
            for a, ds in attrs.items():
                arr = pd.GetArray(a)
                if arr is not None and np.array_equal(vtk_to_numpy(arr), f[ds][:]):
                    match += 1
            p = vtk_to_numpy(d.GetPoints().GetData())
            ref = f[xy][:]
            same &= p.shape[0] == ref.shape[0] and np.array_equal(p[:, :2], ref)
        want_arrays = sum(len(a) for a, _ in want.values())
    print("%s %s points %d cells %d times 0 arrays %d %s match %d positions %s grids %d of %d attributes %d" % (
        name, os.path.basename(xmf), pts, cells, arrays, ",".join(sorted(names)), match,
        "same" if same else "differ", len(names), len(want), want_arrays), flush=True)


def main():
    name, files = sys.argv[1], sys.argv[2:]
    for xmf in files:
        if os.path.basename(xmf) == "analysis.xmf":
            analysis(name, xmf, READERS[name](xmf))
            continue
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
