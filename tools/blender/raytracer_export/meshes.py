"""Evaluated Blender geometry (modifiers and transforms applied) -> one OBJ + MTL."""

import os

import numpy as np

from .convert import safe_name

GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}

# Blender world (x, y, z) -> ours (x, z, y); see convert.py for why a reflection.
AXES = np.array([[1, 0, 0], [0, 0, 1], [0, 1, 0]], dtype=np.float64)


def _fmt(key, values):
    return key + " " + " ".join(f"{v:.6g}" for v in values)


def _rows(key, array):
    """OBJ lines for the rows of a float array (lists format much faster than numpy scalars)."""
    return "\n".join(key + " " + " ".join(f"{x:.7g}" for x in row) for row in np.asarray(array).tolist()) + "\n"


class ObjWriter:
    def __init__(self, folder, stem, materials, report):
        self.folder = folder
        self.obj_name = stem + ".obj"
        self.mtl_name = stem + ".mtl"
        self.materials = materials  # MaterialExporter
        self.report = report
        self.mtl_names = {}  # Blender material (or None) -> MTL name
        self.mtl_entries = []  # (name, entry, source name)
        self.taken = set()
        self.vertex_count = self.uv_count = self.normal_count = 0
        self.triangles = 0
        self.bounds = [np.full(3, np.inf), np.full(3, -np.inf)]
        self.file = open(os.path.join(folder, self.obj_name), "w", encoding="utf-8")
        self.file.write(f"# exported from Blender by tools/blender/export.py\n# Y-up (Blender Z-up with Y and Z swapped), "
                        f"windings reversed to keep the normals\nmtllib {self.mtl_name}\n")

    def material_name(self, material):
        key = material.name if material is not None else None
        if key not in self.mtl_names:
            entry, emissive = self.materials.export(material)
            name = safe_name(key or "blender_default", self.taken)
            self.mtl_names[key] = (name, emissive)
            self.mtl_entries.append((name, entry, key))
        return self.mtl_names[key]

    def add(self, obj, matrix, mesh):
        """Write one evaluated mesh with its world matrix."""
        mesh.calc_loop_triangles()
        n_tri = len(mesh.loop_triangles)
        if n_tri == 0:
            return
        where = f"object {obj.name!r}"
        n_vert = len(mesh.vertices)
        co = np.empty(n_vert * 3, dtype=np.float64)
        mesh.vertices.foreach_get("co", co)
        m = np.array(matrix, dtype=np.float64)
        world = co.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3]
        ours = world @ AXES.T
        self.bounds[0] = np.minimum(self.bounds[0], ours.min(axis=0))
        self.bounds[1] = np.maximum(self.bounds[1], ours.max(axis=0))

        tri_vert = np.empty(n_tri * 3, dtype=np.int64)
        mesh.loop_triangles.foreach_get("vertices", tri_vert)
        tri_loop = np.empty(n_tri * 3, dtype=np.int64)
        mesh.loop_triangles.foreach_get("loops", tri_loop)
        smooth = np.empty(n_tri, dtype=bool)
        mesh.loop_triangles.foreach_get("use_smooth", smooth)
        mat_index = np.empty(n_tri, dtype=np.int64)
        mesh.loop_triangles.foreach_get("material_index", mat_index)
        tri_vert = tri_vert.reshape(-1, 3)
        tri_loop = tri_loop.reshape(-1, 3)

        # Corner normals carry smooth shading, sharp edges and custom normals.
        # Normals take the inverse transpose of the matrix (the axis swap is
        # its own inverse transpose).
        has_smooth = bool(smooth.any())
        if has_smooth:
            n_loop = len(mesh.loops)
            normals = np.empty(n_loop * 3, dtype=np.float64)
            if hasattr(mesh, "corner_normals"):
                mesh.corner_normals.foreach_get("vector", normals)
            else:  # Blender < 4.1
                mesh.calc_normals_split()
                mesh.loops.foreach_get("normal", normals)
            inv_t = np.linalg.inv(m[:3, :3]).T
            normals = normals.reshape(-1, 3) @ inv_t.T @ AXES.T
            normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
        uv_layer = mesh.uv_layers.active
        if uv_layer is not None:
            uvs = np.empty(len(mesh.loops) * 2, dtype=np.float64)
            uv_layer.data.foreach_get("uv", uvs)
            uvs = uvs.reshape(-1, 2)

        # A negative-determinant matrix (a mirror modifier is already applied,
        # this is an object scaled by -1) turns the faces inside out once more.
        flip = np.linalg.det(m[:3, :3]) < 0
        f = self.file
        f.write(f"o {safe_name(obj.name, set())}\n")
        f.write(_rows("v", ours))
        if uv_layer is not None:
            f.write(_rows("vt", uvs))
        if has_smooth:
            f.write(_rows("vn", normals))

        slots = [s.material for s in obj.material_slots] if obj.material_slots else []
        back_copies = []  # (MTL name, triangles as written) of open emitting surfaces
        # Reversed winding (0, 2, 1) undoes the reflection of the axis change;
        # `flip` undoes a mirroring object matrix.
        order = [0, 1, 2] if flip else [0, 2, 1]
        for index in np.unique(mat_index):
            material = slots[index] if 0 <= index < len(slots) else None
            name, emissive = self.material_name(material)
            f.write(f"usemtl {name}\n")
            sel = np.nonzero(mat_index == index)[0]
            # OBJ indices are 1-based and global across the file's objects.
            v = (tri_vert[sel][:, order] + self.vertex_count + 1).tolist()
            loops = tri_loop[sel][:, order]
            vt = (loops + self.uv_count + 1).tolist() if uv_layer is not None else None
            vn = (loops + self.normal_count + 1).tolist() if has_smooth else None
            lines = []
            for i, is_smooth in enumerate(smooth[sel].tolist()):
                if is_smooth:
                    t = vt[i] if vt else ("", "", "")
                    n = vn[i]
                    lines.append(f"f {v[i][0]}/{t[0]}/{n[0]} {v[i][1]}/{t[1]}/{n[1]} {v[i][2]}/{t[2]}/{n[2]}")
                elif vt:
                    lines.append(f"f {v[i][0]}/{vt[i][0]} {v[i][1]}/{vt[i][1]} {v[i][2]}/{vt[i][2]}")
                else:
                    lines.append(f"f {v[i][0]} {v[i][1]} {v[i][2]}")
            f.write("\n".join(lines) + "\n")
            if emissive and not _is_closed(tri_vert[sel]):
                back_copies.append((name, tri_vert[sel][:, order]))
        self.vertex_count += n_vert
        if uv_layer is not None:
            self.uv_count += len(mesh.loops)
        if has_smooth:
            self.normal_count += len(mesh.loops)
        self.triangles += n_tri
        for name, written in back_copies:
            self.add_back_copy(where, name, ours, written)

    def add_back_copy(self, where, name, points, written):
        """Cycles' emission shader emits from both sides of a face, ours from
        the front (geometric normal) side only. An open emitting surface (a
        panel, a plane) gets a copy facing the other way, set back by a hair
        behind it: each copy's black back is hidden behind the other one, and
        the light BVH's normal cones keep each copy from being sampled for
        points it cannot light."""
        p = points[written]  # (n, 3 corners, 3)
        face_normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])  # front side as written, area-weighted
        vertex_normal = np.zeros_like(points)
        for c in range(3):
            np.add.at(vertex_normal, written[:, c], face_normal)
        used = np.unique(written)
        lengths = np.linalg.norm(vertex_normal[used], axis=1, keepdims=True)
        # Far above our self-intersection offset (2e-5 x |p|) and float error.
        eps = 1e-4 * max(1.0, float(np.abs(points[used]).max()))
        shifted = points[used] - eps * vertex_normal[used] / np.maximum(lengths, 1e-30)
        remap = np.full(len(points), -1, dtype=np.int64)
        remap[used] = np.arange(len(used))
        f = self.file
        f.write(f"# back side of the emitting surface {name} (Cycles emits from both sides)\n")
        f.write(_rows("v", shifted))
        f.write(f"usemtl {name}\n")
        base = self.vertex_count + 1
        f.write("\n".join(f"f {base + remap[a]} {base + remap[c]} {base + remap[b]}" for a, b, c in written) + "\n")
        self.vertex_count += len(used)
        self.triangles += len(written)
        self.report.info(f"{where}: open emitting surface {name!r} made two-sided as in Cycles (a reversed copy "
                         f"{eps:.2g} behind it)")

    def close(self):
        self.file.close()
        with open(os.path.join(self.folder, self.mtl_name), "w", encoding="utf-8") as f:
            f.write("# exported from Blender by tools/blender/export.py (see docs/blender.md for the mapping)\n")
            for name, entry, source in self.mtl_entries:
                f.write(f"\nnewmtl {name}\n")
                if source is not None and source != name:
                    f.write(f"# Blender material {source!r}\n")
                for key in ("Kd", "Pr", "Pm", "Ke", "d", "Ni", "illum", "Tf", "map_Kd"):
                    if key not in entry:
                        continue
                    value = entry[key]
                    if isinstance(value, str):
                        f.write(f"{key} {value}\n")
                    elif isinstance(value, int):
                        f.write(f"{key} {value}\n")
                    elif isinstance(value, float):
                        f.write(f"{key} {value:.6g}\n")
                    else:
                        f.write(_fmt(key, value) + "\n")


def _is_closed(triangles):
    """Every edge shared by exactly two of these triangles."""
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    edges.sort(axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return bool(np.all(counts == 2))
