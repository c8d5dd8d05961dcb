#!/usr/bin/env python3
"""Writes the map test data and demo maps with independent writers.

  pip install numpy plyfile pypcd4 trimesh octomap-python
  python3 scripts/make_map_data.py

Outputs (committed, so a clone tests without these tools):
  tests/data/maps/*        one wall (x from 2.0 to 2.2, y and z from 0 to 2)
                           in every format, and expected.json with the
                           writers' own numbers (counts, bounds, sums)
  assets/problems/*.pcd, *.bt, *.glb   the demo maps

quadplan's readers are never used here. OctoMap files come from the OctoMap
library itself (octomap-python), point clouds from pypcd4 and plyfile,
meshes from trimesh and plyfile.
"""

import json
import os

import numpy as np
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
    # graph puts them together as the wall.
    half = trimesh.creation.box(extents=[0.2, 1.0, 2.0])
    scene = trimesh.Scene()
    scene.add_geometry(half, node_name="left", transform=trimesh.transformations.translation_matrix([2.1, 0.5, 1.0]))
    turn = trimesh.transformations.rotation_matrix(np.pi, [0, 0, 1])
    move = trimesh.transformations.translation_matrix([2.1, 1.5, 1.0])
    scene.add_geometry(half, node_name="right", geom_name="right", transform=move @ turn)
    scene.export(os.path.join(DATA, "wall.glb"))
    with open(os.path.join(DATA, "wall.gltf"), "wb") as f:
        f.write(trimesh.exchange.gltf.export_gltf(scene, embed_buffers=True)["model.gltf"])
    dumped = scene.dump(concatenate=True)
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
    clouds()
    octomaps()
    demos()
    with open(os.path.join(DATA, "expected.json"), "w") as f:
        json.dump(expected, f, indent=1, sort_keys=True)
        f.write("\n")
    print("wrote", sorted(expected))
