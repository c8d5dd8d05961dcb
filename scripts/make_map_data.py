#!/usr/bin/env python3
"""Writes the map test data and demo maps with independent writers.

  pip install numpy plyfile pypcd4 trimesh octomap-python pycollada pygltflib
  python3 scripts/make_map_data.py

Outputs (committed, so a clone tests without these tools):
  tests/data/maps/*        one wall (x from 2.0 to 2.2, y and z from 0 to 2
                           in quadplan's frame, Z up, metres) in every
                           format, and expected.json with the writers' own
                           numbers (counts, bounds, sums, and for Collada
                           and quantized glTF every triangle's corners in
                           the file's own frame and unit)
  assets/problems/*.pcd, *.bt, *.glb   the demo maps

quadplan's readers are never used here. OctoMap files come from the OctoMap
library itself (octomap-python), point clouds from pypcd4 and plyfile,
meshes from trimesh and plyfile, Collada from pycollada (whose own scene
walk gives the corners expected.json holds), quantized, interleaved and
sparse glTF from pygltflib.

glTF files are Y up (as the format says; quadplan turns them to Z up), so
the walls in them are written at glTF's (x, z, -y) of quadplan's (x, y, z).
"""

import datetime
import json
import os
import struct

import collada
import numpy as np
import pygltflib
import octomap
import plyfile
import pypcd4
import trimesh

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
DATA = os.path.join(ROOT, "tests", "data", "maps")
ASSETS = os.path.join(ROOT, "assets", "problems")
rng = np.random.default_rng(20)
expected = {}


def bounds(v):
    v = np.asarray(v, dtype=np.float64)
    return {"min": v.min(axis=0).tolist(), "max": v.max(axis=0).tolist()}


def wall_mesh():
    box = trimesh.creation.box(extents=[0.2, 2.0, 2.0])
    box.apply_translation([2.1, 1.0, 1.0])
    return box


def wall_points(spacing=0.08):
    """Points on both faces and the edges of the wall, a scan-like cloud."""
    ys = np.arange(0.0, 2.0 + 1e-9, spacing)
    zs = np.arange(0.0, 2.0 + 1e-9, spacing)
    yy, zz = np.meshgrid(ys, zs)
    pts = []
    for x in (2.0, 2.2):
        pts.append(np.stack([np.full(yy.size, x), yy.ravel(), zz.ravel()], axis=1))
    return np.concatenate(pts).astype(np.float32)


def with_nans(p, k=3):
    """The cloud with k invalid points (NaN and inf), as a not-dense scan."""
    bad = np.array([[np.nan, np.nan, np.nan], [np.inf, 0.0, 0.0], [0.0, np.nan, 1.0]], np.float32)
    return np.concatenate([p[:5], bad[:k], p[5:]]).astype(np.float32)


def cloud_expected(p):
    finite = p[np.all(np.isfinite(p), axis=1)].astype(np.float64)
    return {
        "points": int(len(finite)),
        "skipped": int(len(p) - len(finite)),
        "sum": finite.sum(axis=0).tolist(),
        **bounds(finite),
    }


# quadplan's frame (Z up) to glTF's (Y up): (x, y, z) -> (x, z, -y).
Y_UP_OF = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]])

# Collada's <up_axis> (COLLADA 1.4.1 spec, asset/up_axis: X_UP has right
# -Y, up +X, in +Z; Y_UP right +X, up +Y, in +Z; Z_UP right +X, up +Z, in
# -Y): the file's axes in quadplan's Z-up frame, file -> quadplan.
COLLADA_AXES = {
    "X_UP": np.array([[0.0, -1, 0], [0, 0, -1], [1, 0, 0]]),
    "Y_UP": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
    "Z_UP": np.eye(3),
}


def box_corners(centre, extents):
    c = np.asarray(centre, float)
    h = np.asarray(extents, float) / 2
    return np.array([c + h * [sx, sy, sz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)])


# The box's faces as quads of box_corners' order, outward, and as triangles.
BOX_QUADS = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
BOX_TRIS = [t for q in BOX_QUADS for t in ([q[0], q[1], q[2]], [q[0], q[2], q[3]])]


def collada_file(path, up, unit, build):
    """A Collada document with `up` axis and `unit` (None: no <unit>),
    its geometry and nodes made by build(dae, to_file); `to_file` takes a
    quadplan-frame point or vector (metres) to the file's frame and unit.
    Returns what pycollada's own scene walk reads back: every triangle's
    corners in the file's frame."""
    dae = collada.Collada()
    # Fixed dates, so that a rerun writes the same bytes.
    dae.assetInfo.created = dae.assetInfo.modified = datetime.datetime(2026, 1, 1)
    dae.assetInfo.upaxis = up
    if unit is not None:
        dae.assetInfo.unitname, dae.assetInfo.unitmeter = unit
    scale = 1.0 if unit is None else unit[1]
    axes = COLLADA_AXES[up]
    to_file = lambda v: axes.T @ np.asarray(v, float) / scale
    nodes = build(dae, to_file, axes)
    top = collada.scene.Scene("scene", nodes)
    dae.scenes.append(top)
    dae.scene = top
    dae.write(path)
    back = collada.Collada(path)
    tris = []
    for bound in back.scene.objects("geometry"):
        for prim in bound.primitives():
            if isinstance(prim, collada.polylist.BoundPolylist):
                prim = prim.triangleset()
            tris.extend(t.vertices.tolist() for t in prim.triangles())
    return {"triangles": tris, "up_axis": up, "meter": scale}


def collada_box(dae, gid, corners, quads=False):
    src = collada.source.FloatSource(gid + "-positions", np.asarray(corners).ravel(), ("X", "Y", "Z"))
    geom = collada.geometry.Geometry(dae, gid, gid, [src])
    inputs = collada.source.InputList()
    inputs.addInput(0, "VERTEX", "#" + gid + "-positions")
    if quads:
        prim = geom.createPolylist(np.array(BOX_QUADS).ravel(), np.full(6, 4), inputs, None)
    else:
        prim = geom.createTriangleSet(np.array(BOX_TRIS).ravel(), inputs, None)
    geom.primitives.append(prim)
    dae.geometries.append(geom)
    return geom


def collada_scenes():
    S = collada.scene
    # Z up, no <unit> (metres): a box about the origin, moved by <translate>.
    def zup(dae, to_file, axes):
        g = collada_box(dae, "wall", box_corners([0, 0, 0], [0.2, 2.0, 2.0]))
        return [S.Node("wall", [S.GeometryNode(g, [])], [S.TranslateTransform(2.1, 1.0, 1.0)])]

    # Y up in inches, as Blender, FreeCAD and SketchUp write: the box about
    # the origin, moved and turned by a <matrix> (a quarter turn about the
    # file's up axis, so that a transposed matrix lands elsewhere).
    def yup(dae, to_file, axes):
        corners = [to_file(c) for c in box_corners([0, 0, 0], [2.0, 0.2, 2.0])]
        g = collada_box(dae, "wall", corners)
        turn = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 0, 1])[:3, :3]
        m = np.eye(4)
        m[:3, :3] = axes.T @ turn @ axes
        m[:3, 3] = to_file([2.1, 1.0, 1.0])
        return [S.Node("wall", [S.GeometryNode(g, [])], [S.MatrixTransform(m.ravel())])]

    # X up in decimetres, a polylist of quads, nested nodes: the building
    # node moves, turns and doubles what it holds; a grouping node in it
    # holds the two halves, each an <instance_node> of one library node,
    # placed by a <matrix> and by <scale>, <rotate>, <translate>, <rotate>.
    def nested(dae, to_file, axes):
        half = collada_box(dae, "half", [to_file(c) for c in box_corners([0, 0, 0], [0.2, 1.0, 2.0])], quads=True)
        inner = S.Node("half-shape", [S.GeometryNode(half, [])])
        lib = S.Node("half-node", [inner])
        dae.nodes.append(lib)
        t0 = np.array([2.1, 1.0, 1.0])
        rot = lambda deg: S.RotateTransform(*(axes.T @ [0, 0, 1]), deg)
        tr = lambda v: S.TranslateTransform(*to_file(v))
        tf = trimesh.transformations
        building = tf.translation_matrix(t0) @ tf.rotation_matrix(np.pi / 2, [0, 0, 1]) @ tf.scale_matrix(2.0)
        left_q = np.linalg.inv(building) @ tf.translation_matrix([2.1, 0.5, 1.0])
        p = np.eye(4)
        p[:3, :3] = axes  # file -> quadplan directions; the unit cancels in a conjugate of a similarity
        # ... except in translations: conjugate with the unit scale too.
        unit = dae.assetInfo.unitmeter
        p[:3, :3] *= unit
        left_file = np.linalg.inv(p) @ left_q @ p
        left = S.Node("left", [S.NodeNode(lib)], [S.MatrixTransform(left_file.ravel())])
        right = S.Node(
            "right",
            [S.NodeNode(lib)],
            [S.ScaleTransform(0.5, 0.5, 0.5), rot(-90), tr(np.array([2.1, 1.5, 1.0]) - t0), rot(180)],
        )
        group = S.Node("halves", [left, right])
        return [S.Node("building", [group], [tr(t0), rot(90), S.ScaleTransform(2.0, 2.0, 2.0)])]

    for name, up, unit, build in [
        ("wall_zup.dae", "Z_UP", None, zup),
        ("wall_yup_inch.dae", "Y_UP", ("inch", 0.0254), yup),
        ("wall_nodes.dae", "X_UP", ("decimeter", 0.1), nested),
    ]:
        expected[name] = collada_file(os.path.join(DATA, name), up, unit, build)


def quantized_gltf():
    """The wall in three pieces along y, Y up, in one GLB: SHORT
    normalized positions interleaved with BYTE normals (KHR_mesh_quantization,
    dequantized by the node's scale and translation), UNSIGNED_BYTE
    positions (not normalized) with UNSIGNED_BYTE indices, and FLOAT
    positions whose sparse accessor moves four of the eight corners; two
    scenes, the default (1) the wall, the other a decoy box far away."""
    blob = bytearray()
    views, accessors, meshes, nodes = [], [], [], []
    G = pygltflib

    def view(data, stride=None):
        while len(blob) % 4:
            blob.append(0)
        views.append(G.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(data), byteStride=stride))
        blob.extend(data)
        return len(views) - 1

    def accessor(**kw):
        accessors.append(G.Accessor(**kw))
        return len(accessors) - 1

    def mesh(position, indices=None):
        attrs = G.Attributes(POSITION=position)
        meshes.append(G.Mesh(primitives=[G.Primitive(attributes=attrs, indices=indices)]))
        return len(meshes) - 1

    idx16 = view(np.array(BOX_TRIS, np.uint16).tobytes())
    tri_index = accessor(bufferView=idx16, componentType=G.UNSIGNED_SHORT, count=36, type=G.SCALAR)
    out = {}
    world_tris = []

    def place(corners_local, matrix):
        w = (matrix @ np.c_[corners_local, np.ones(8)].T).T[:, :3]
        world_tris.extend([w[i].tolist() for i in t] for t in BOX_TRIS)

    # Left, y 0..0.8: corners at -1 and +1 of a unit box in SHORT
    # normalized (x: -1..0.5, so a half step is written too), the node
    # scaling and moving it to the piece in glTF's frame.
    lo, hi = Y_UP_OF[:3, :3] @ [2.0, 0.0, 0.0], Y_UP_OF[:3, :3] @ [2.2, 0.8, 2.0]
    gmin, gmax = np.minimum(lo, hi), np.maximum(lo, hi)
    local = np.array([[sx, sy, sz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 0.5)])
    q = np.round(local * 32767).astype(np.int16)
    deq = np.maximum(q / 32767.0, -1.0)
    scale = (gmax - gmin) / (deq.max(0) - deq.min(0))
    trans = gmin - deq.min(0) * scale
    inter = bytearray()
    for row in q:
        inter += struct.pack("<3h2x3b1x", *row, 0, 127, 0)
    v = view(bytes(inter), stride=12)
    pos = accessor(bufferView=v, byteOffset=0, componentType=G.SHORT, normalized=True, count=8, type=G.VEC3,
                   min=deq.min(0).tolist(), max=deq.max(0).tolist())
    accessor(bufferView=v, byteOffset=8, componentType=G.BYTE, normalized=True, count=8, type=G.VEC3)
    nodes.append(G.Node(name="left", mesh=mesh(pos, tri_index), translation=trans.tolist(), scale=scale.tolist()))
    place(deq, trimesh.transformations.translation_matrix(trans) @ np.diag([*scale, 1.0]))

    # Right, y 1.2..2: UNSIGNED_BYTE positions, not normalized, in cm from
    # the piece's corner; UNSIGNED_BYTE indices.
    lo, hi = Y_UP_OF[:3, :3] @ [2.0, 1.2, 0.0], Y_UP_OF[:3, :3] @ [2.2, 2.0, 2.0]
    gmin, gmax = np.minimum(lo, hi), np.maximum(lo, hi)
    cm = np.round(box_corners((gmax - gmin) / 2, gmax - gmin) * 100).astype(np.uint8)
    packed = b"".join(struct.pack("<3B1x", *c) for c in cm)
    pos = accessor(bufferView=view(packed, stride=4), componentType=G.UNSIGNED_BYTE, count=8, type=G.VEC3,
                   min=cm.min(0).tolist(), max=cm.max(0).tolist())
    idx8 = accessor(bufferView=view(np.array(BOX_TRIS, np.uint8).tobytes()), componentType=G.UNSIGNED_BYTE,
                    count=36, type=G.SCALAR)
    nodes.append(G.Node(name="right", mesh=mesh(pos, idx8), translation=gmin.tolist(), scale=[0.01] * 3))
    place(cm.astype(float), trimesh.transformations.translation_matrix(gmin) @ np.diag([0.01, 0.01, 0.01, 1.0]))

    # Middle, y 0.8..1.2: FLOAT corners of y 0.8..1.0 in the buffer; the
    # sparse accessor moves the four at y = 1.0 to y = 1.2 (glTF z = -1.2).
    base = np.array([Y_UP_OF[:3, :3] @ c for c in box_corners([2.1, 0.9, 1.0], [0.2, 0.2, 2.0])], np.float32)
    moved = [i for i in range(8) if base[i][2] < -0.95]
    final = base.copy()
    for i in moved:
        final[i][2] = -1.2
    bv = view(base.tobytes())
    sparse = G.Sparse(
        count=len(moved),
        indices=G.AccessorSparseIndices(bufferView=view(np.array(moved, np.uint16).tobytes()), componentType=G.UNSIGNED_SHORT),
        values=G.AccessorSparseValues(bufferView=view(final[moved].tobytes())),
    )
    pos = accessor(bufferView=bv, componentType=G.FLOAT, count=8, type=G.VEC3, sparse=sparse,
                   min=final.min(0).tolist(), max=final.max(0).tolist())
    nodes.append(G.Node(name="middle", mesh=mesh(pos, tri_index)))
    place(final.astype(float), np.eye(4))

    # A decoy in the other scene: the left piece's mesh, 10 m off.
    nodes.append(G.Node(name="decoy", mesh=0, translation=[10.0, 0.0, 0.0]))
    gltf = G.GLTF2(
        asset=G.Asset(version="2.0", generator="quadplan scripts/make_map_data.py (pygltflib)"),
        scene=1,
        scenes=[G.Scene(nodes=[3]), G.Scene(nodes=[0, 1, 2])],
        nodes=nodes, meshes=meshes, accessors=accessors, bufferViews=views,
        buffers=[G.Buffer(byteLength=len(blob))],
        extensionsUsed=["KHR_mesh_quantization"],
        extensionsRequired=["KHR_mesh_quantization"],
    )
    gltf.set_binary_blob(bytes(blob))
    gltf.save_binary(os.path.join(DATA, "wall_quantized.glb"))
    expected["wall_quantized.glb"] = {"triangles": world_tris}


def meshes():
    box = wall_mesh()
    box.export(os.path.join(DATA, "wall_ascii.stl"), file_type="stl_ascii")
    box.export(os.path.join(DATA, "wall_binary.stl"), file_type="stl")
    expected["wall_ascii.stl"] = {"triangles": len(box.faces), **bounds(box.vertices)}
    expected["wall_binary.stl"] = {"triangles": len(box.faces), **bounds(box.vertices)}
    # PLY with quad faces, big-endian, via plyfile.
    lo, hi = box.bounds
    corners = np.array([[x, y, z] for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0])])
    quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    vert = np.array([tuple(c) for c in corners], dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")])
    face = np.array([(q,) for q in quads], dtype=[("vertex_indices", "i4", (4,))])
    plyfile.PlyData(
        [plyfile.PlyElement.describe(vert, "vertex"), plyfile.PlyElement.describe(face, "face")],
        byte_order=">",
    ).write(os.path.join(DATA, "wall_mesh.ply"))
    expected["wall_mesh.ply"] = {"vertices": 8, "triangles": 12, **bounds(corners)}
    # glTF: two half walls under nodes that move and turn them; the scene
    # graph puts them together as the wall. Y up: each node's transform is
    # taken to glTF's frame (Y_UP_OF, below).
    half = trimesh.creation.box(extents=[0.2, 1.0, 2.0])
    scene = trimesh.Scene()
    left = trimesh.transformations.translation_matrix([2.1, 0.5, 1.0])
    scene.add_geometry(half, node_name="left", transform=Y_UP_OF @ left)
    turn = trimesh.transformations.rotation_matrix(np.pi, [0, 0, 1])
    move = trimesh.transformations.translation_matrix([2.1, 1.5, 1.0])
    scene.add_geometry(half, node_name="right", geom_name="right", transform=Y_UP_OF @ move @ turn)
    scene.export(os.path.join(DATA, "wall.glb"))
    with open(os.path.join(DATA, "wall.gltf"), "wb") as f:
        f.write(trimesh.exchange.gltf.export_gltf(scene, embed_buffers=True)["model.gltf"])
    dumped = scene.to_geometry()
    # Bounds in glTF's own frame (Y up), as trimesh wrote them.
    e = {"triangles": len(dumped.faces), **bounds(dumped.vertices)}
    expected["wall.glb"] = e
    expected["wall.gltf"] = e


def clouds():
    p = with_nans(wall_points())
    e = cloud_expected(p)
    intensity = rng.random(len(p)).astype(np.float32)
    for enc in ("ascii", "binary", "binary_compressed"):
        pc = pypcd4.PointCloud.from_points(
            [p[:, 0], p[:, 1], p[:, 2], intensity],
            ("x", "y", "z", "intensity"),
            (np.float32, np.float32, np.float32, np.float32),
        )
        name = f"wall_{enc}.pcd"
        pc.save(os.path.join(DATA, name), encoding=pypcd4.Encoding(enc))
        expected[name] = e
    vert = np.array(
        [tuple(r) + (int(i * 255),) for r, i in zip(p.tolist(), intensity)],
        dtype=[("x", "f4"), ("y", "f4"), ("z", "f4"), ("red", "u1")],
    )
    plyfile.PlyData([plyfile.PlyElement.describe(vert, "vertex")], text=True).write(
        os.path.join(DATA, "wall_cloud.ply")
    )
    expected["wall_cloud.ply"] = e
    np.savetxt(os.path.join(DATA, "wall.xyz"), np.column_stack([p, intensity]), fmt="%.7g")
    expected["wall.xyz"] = e


def occupied_leaves(path):
    """The occupied leaves as OctoMap itself reads them back."""
    t = octomap.OcTree(0.1)
    t.readBinary(path.encode())
    out = []
    for leaf in t.begin_leafs():
        if t.isNodeOccupied(leaf):
            out.append([*map(float, leaf.getCoordinate()), float(leaf.getSize())])
    out.sort()
    return out, t.size()


def octree(res, cells, path):
    t = octomap.OcTree(res)
    for c in cells:
        t.updateNode(np.asarray(c, dtype=np.float64), True)
    # A few free cells, as a sensor's rays leave behind.
    for c in cells[::7]:
        t.updateNode(np.asarray(c, dtype=np.float64) + [-0.5, 0.0, 0.0], False)
    t.updateInnerOccupancy()
    t.writeBinary(path.encode())


def octomaps():
    res = 0.1
    # The wall, x from 2.0 to 2.2: cells 20 and 21 pair up, so OctoMap
    # prunes them into 0.2 m cubes.
    cells = [
        [2.0 + (i + 0.5) * res, (j + 0.5) * res, (k + 0.5) * res]
        for i in range(2)
        for j in range(20)
        for k in range(20)
    ]
    path = os.path.join(DATA, "wall.bt")
    octree(res, cells, path)
    leaves, size = occupied_leaves(path)
    expected["wall.bt"] = {"nodes": size, "leaves": leaves, "resolution": res}


def demos():
    # A room's dividing wall with a doorway, scanned: points every 5 cm
    # with 5 mm of noise, and the invalid returns a depth camera gives.
    s = 0.05
    pts = []
    for y in np.arange(0.0, 4.0 + 1e-9, s):
        for z in np.arange(0.0, 2.5 + 1e-9, s):
            if 2.2 <= y <= 3.2 and z <= 2.0:
                continue
            for x in (2.45, 2.55):
                pts.append([x, y, z])
    p = np.array(pts, np.float32) + rng.normal(0.0, 0.005, (len(pts), 3)).astype(np.float32)
    p[rng.choice(len(p), 40, replace=False)] = np.nan
    pc = pypcd4.PointCloud.from_points(p, ("x", "y", "z"), (np.float32,) * 3)
    pc.save(os.path.join(ASSETS, "scanned_room.pcd"), encoding=pypcd4.Encoding.BINARY_COMPRESSED)
    # An OctoMap of pillars: 0.2 m square, 2 m tall, between start and goal.
    res = 0.1
    cells = []
    for (px, py) in [(1.5, 0.4), (1.5, 1.6), (2.5, 1.0), (2.5, -0.2), (2.5, 2.2), (3.5, 0.4), (3.5, 1.6)]:
        for i in range(2):
            for j in range(2):
                for k in range(20):
                    cells.append([px + (i - 0.5) * res, py + (j - 0.5) * res, (k + 0.5) * res])
    octree(res, cells, os.path.join(ASSETS, "pillars.bt"))
    # A building as glTF (Y up, as Blender exports): a hall with two inner
    # walls, each with an opening at the other end.
    scene = trimesh.Scene()

    def wall(name, extents, centre):
        # quadplan's (x, y, z) is glTF's (x, z, -y).
        b = trimesh.creation.box(extents=[extents[0], extents[2], extents[1]])
        m = trimesh.transformations.translation_matrix([centre[0], centre[2], -centre[1]])
        scene.add_geometry(b, node_name=name, geom_name=name, transform=m)

    wall("floor", [6.0, 4.0, 0.1], [3.0, 2.0, -0.05])
    wall("inner_a", [0.1, 3.0, 2.5], [2.0, 1.5, 1.25])
    wall("inner_b", [0.1, 3.0, 2.5], [4.0, 2.5, 1.25])
    scene.export(os.path.join(ASSETS, "building.glb"))


if __name__ == "__main__":
    os.makedirs(DATA, exist_ok=True)
    meshes()
    collada_scenes()
    quantized_gltf()
    clouds()
    octomaps()
    demos()
    with open(os.path.join(DATA, "expected.json"), "w") as f:
        json.dump(expected, f, indent=1, sort_keys=True)
        f.write("\n")
    print("wrote", sorted(expected))
