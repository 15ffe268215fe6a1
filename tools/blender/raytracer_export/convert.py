"""Axis change, the report of what could not be mapped, small helpers.

Blender is right-handed and Z-up. Our renderer is Y-up, but its camera puts
the image's right-hand direction at cross(up, forward) (SCENE_FORMAT.md,
"Orientation"), which is the left-handed convention: a proper rotation
from Blender's axes would give a mirrored picture (the coursework report's
complaint). So the change of axes is the reflection that swaps Y and Z:

    ours = (x_b, z_b, y_b)

Its determinant is -1, which cancels the camera's handedness, so the picture
matches Blender's camera view. Because it is a reflection it also reverses
every cross product: triangle windings are written reversed (geometric
normals and one-sided emitters keep facing the way they faced in Blender),
and an area light's half edges are ordered so that u x v is its emitting
side.
"""

import re


def to_ours(v):
    """A point or direction from Blender's world frame to ours."""
    return [float(v[0]), float(v[2]), float(v[1])]


def rounded(values, digits=6):
    """Floats for the JSON file, without binary noise (0.30000001 -> 0.3)."""
    return [float(f"{x:.{digits}g}") for x in values]


def safe_name(name, taken):
    """An MTL/file name: no spaces (MTL names end at whitespace), unique."""
    base = re.sub(r"[^A-Za-z0-9_.-]+", "_", name) or "material"
    out, n = base, 1
    while out in taken:
        n += 1
        out = f"{base}.{n}"
    taken.add(out)
    return out


class ExportError(Exception):
    """Something the exporter refuses (the scene would be wrong, not approximate)."""


class Report:
    """One line per thing that could not be mapped exactly; never a silent change."""

    def __init__(self):
        self.warnings = []
        self.infos = []
        self._seen = set()

    def warn(self, what, message):
        line = f"{what}: {message}"
        if line not in self._seen:
            self._seen.add(line)
            self.warnings.append(line)

    def info(self, message):
        self.infos.append(message)
