"""Read yadefoam's ParaView files back with VTK and print what VTK sees as JSON.

Usage: /usr/bin/python3 read_back.py FILE...   (FILE: a .pvd, .vtp or .vtr)

A .pvd is parsed as XML (vtkPVDReader belongs to ParaView, not VTK) and every file it
lists is read with VTK's own XML reader. Floating-point values are printed as the 64-bit
pattern of the double VTK holds (an integer), so the caller can compare them exactly.
Any error or warning VTK reports (through its output window) makes the script fail.
"""
import json
import os
import struct
import sys
import xml.etree.ElementTree as ET

import vtk

OUTPUT = vtk.vtkStringOutputWindow()
vtk.vtkOutputWindow.SetInstance(OUTPUT)

FLOAT_TYPES = (vtk.VTK_FLOAT, vtk.VTK_DOUBLE)


def bits(x):
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def array(arr):
    n, k = arr.GetNumberOfTuples(), arr.GetNumberOfComponents()
    is_float = arr.GetDataType() in FLOAT_TYPES
    values = []
    for i in range(n):
        for c in range(k):
            v = arr.GetComponent(i, c)
            values.append(bits(v) if is_float else int(v))
    return {"type": arr.GetDataTypeAsString(), "components": k, "values": values}


def attributes(data):
    out = {}
    for i in range(data.GetNumberOfArrays()):
        arr = data.GetArray(i)
        out[arr.GetName()] = array(arr)
    scalars, vectors = data.GetScalars(), data.GetVectors()
    return {
        "arrays": out,
        "active_scalars": scalars.GetName() if scalars else None,
        "active_vectors": vectors.GetName() if vectors else None,
    }


def cells(cell_array):
    out = []
    ids = vtk.vtkIdList()
    cell_array.InitTraversal()
    while cell_array.GetNextCell(ids):
        out.append([ids.GetId(i) for i in range(ids.GetNumberOfIds())])
    return out


def read(path):
    if path.endswith(".vtp"):
        reader = vtk.vtkXMLPolyDataReader()
    elif path.endswith(".vtr"):
        reader = vtk.vtkXMLRectilinearGridReader()
    else:
        raise SystemExit(f"{path}: unknown extension")
    if not reader.CanReadFile(path):
        raise SystemExit(f"{path}: VTK cannot read this file")
    reader.SetFileName(path)
    reader.Update()
    check(path)
    data = reader.GetOutput()
    out = {"class": data.GetClassName()}
    if isinstance(data, vtk.vtkPolyData):
        pts = data.GetPoints()
        out["points"] = array(pts.GetData()) if pts is not None else None
        out["n_points"] = data.GetNumberOfPoints()
        out["verts"] = cells(data.GetVerts())
        out["polys"] = cells(data.GetPolys())
    else:
        out["dims"] = list(data.GetDimensions())
        out["coords"] = [
            array(c)
            for c in (data.GetXCoordinates(), data.GetYCoordinates(), data.GetZCoordinates())
        ]
        # Bounds of every cell in VTK's cell order, as VTK computes them.
        out["cell_bounds"] = [
            [bits(b) for b in data.GetCell(c).GetBounds()]
            for c in range(data.GetNumberOfCells())
        ]
    out["n_cells"] = data.GetNumberOfCells()
    out["point_data"] = attributes(data.GetPointData())
    out["cell_data"] = attributes(data.GetCellData())
    return out


def check(what):
    text = OUTPUT.GetOutput()
    if text.strip():
        raise SystemExit(f"{what}: VTK reported:\n{text}")


def main():
    result = {}
    for path in sys.argv[1:]:
        if path.endswith(".pvd"):
            root = ET.parse(path).getroot()
            if root.tag != "VTKFile" or root.get("type") != "Collection":
                raise SystemExit(f"{path}: not a VTK collection")
            (collection,) = root.findall("Collection")
            frames = []
            for ds in collection.findall("DataSet"):
                file = ds.get("file")
                frames.append(
                    {
                        "time": bits(float(ds.get("timestep"))),
                        "file": file,
                        "data": read(os.path.join(os.path.dirname(path), file)),
                    }
                )
            result[path] = {"frames": frames}
        else:
            result[path] = read(path)
    json.dump(result, sys.stdout)


main()
