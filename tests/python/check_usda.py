"""scatree's hand-written USDA, read back by Pixar's own USD library (PyPI usd-core).

Usage: check_usda.py SCATREE_BINARY WORK_FOLDER. Runs a small graph that meshes a sphere and
writes it as .usda and .obj, then checks the USD stage against the OBJ and against geometry
computed here. Exits non-zero with a message on any failure.
"""
import json
import math
import pathlib
import shutil
import subprocess
import sys

from pxr import Usd, UsdGeom


def fail(message):
    print("FAILED: " + message)
    sys.exit(1)


def main():
    binary, work = sys.argv[1], pathlib.Path(sys.argv[2])
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    graph = {
        "format": "scatree-graph/1",
        "nodes": {
            "ball": {"type": "sphere", "params": {"center": [0, 1, 0], "radius": 0.5, "voxel_size": 0.05}},
            "mesh": {"type": "convert_vdb", "inputs": ["ball"]},
            "usd": {"type": "rop_geometry", "inputs": ["mesh"], "params": {"path": "tree.usda"}},
            "obj": {"type": "rop_geometry", "inputs": ["mesh"], "params": {"path": "tree.obj"}},
        },
    }
    (work / "g.json").write_text(json.dumps(graph))
    subprocess.run([binary, "run", str(work / "g.json"), "--quiet"], check=True)

    vertices, normals, faces = [], [], []
    for line in (work / "tree.obj").read_text().splitlines():
        words = line.split()
        if words and words[0] == "v":
            vertices.append(tuple(float(x) for x in words[1:4]))
        elif words and words[0] == "vn":
            normals.append(tuple(float(x) for x in words[1:4]))
        elif words and words[0] == "f":
            faces.append(tuple(int(w.split("/")[0]) - 1 for w in words[1:]))

    if len(normals) != len(vertices) or any(abs(math.sqrt(sum(x * x for x in n)) - 1) > 1e-5 for n in normals):
        fail("the OBJ does not hold one unit normal per vertex")
    stage = Usd.Stage.Open(str(work / "tree.usda"))
    if stage is None:
        fail("USD could not open the file")
    prim = stage.GetDefaultPrim()
    if not prim or prim.GetName() != "tree" or prim.GetTypeName() != "Mesh":
        fail("expected a default prim 'tree' of type Mesh, got %s" % prim)
    mesh = UsdGeom.Mesh(prim)
    points = mesh.GetPointsAttr().Get()
    counts = mesh.GetFaceVertexCountsAttr().Get()
    indices = mesh.GetFaceVertexIndicesAttr().Get()
    usd_normals = mesh.GetNormalsAttr().Get()
    if len(points) != len(vertices) or len(counts) != len(faces):
        fail("%d points and %d faces in USD, %d and %d in OBJ" % (len(points), len(counts), len(vertices), len(faces)))
    if any(c != 3 for c in counts) or len(indices) != 3 * len(faces):
        fail("faces are not all triangles")
    if mesh.GetNormalsInterpolation() != UsdGeom.Tokens.vertex or len(usd_normals) != len(points):
        fail("normals are missing or not per vertex")
    for usd, obj in zip(points, vertices):
        if max(abs(a - b) for a, b in zip(usd, obj)) > 1e-6:
            fail("point %s in USD is %s in OBJ" % (tuple(usd), obj))
    if UsdGeom.GetStageUpAxis(stage) != UsdGeom.Tokens.y:
        fail("the up axis is not Y")
    # Geometry computed here: the enclosed volume (positive when wound outward, as USD's
    # right-handed orientation says) near the sphere's, and the extent around the points.
    volume = 0.0
    for k in range(len(faces)):
        a, b, c = (points[indices[3 * k + j]] for j in range(3))
        volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6
    if abs(volume / (4 / 3 * math.pi * 0.125) - 1) > 0.02:
        fail("volume %g, expected about %g" % (volume, 4 / 3 * math.pi * 0.125))
    extent = mesh.GetExtentAttr().Get()
    computed = UsdGeom.Boundable.ComputeExtentFromPlugins(mesh, Usd.TimeCode.Default())
    if max(abs(extent[i][j] - computed[i][j]) for i in range(2) for j in range(3)) > 1e-6:
        fail("extent %s, USD computes %s" % (extent, computed))
    print("1 passed, 0 failed")


if __name__ == "__main__":
    main()
