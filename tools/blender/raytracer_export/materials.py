"""Blender shader node trees -> MTL entries (Kd, Pr, Pm, Ke, d, Ni, illum, Tf, map_Kd).

What our path tracer can express (SCENE_FORMAT.md): a Lambertian lobe plus a
single-scattering GGX lobe with Schlick Fresnel (metallic m mixes them), a
smooth or rough GGX dielectric, emission, and opacity. Each Cycles node maps
onto that as follows; anything else is approximated with one report line.

  Diffuse BSDF         Kd = Color                               (exact at Roughness 0)
  Glossy BSDF (GGX)    Kd = Color, Pm 1, Pr = Roughness        (exact for white; Cycles'
                        Glossy has no Fresnel, our metal is Schlick towards white)
  Glass BSDF (GGX)     illum 7, Ni = IOR, Pr = Roughness, Tf = Color
  Emission             Ke = Color x Strength, Kd 0
  Transparent BSDF     d 0, Tf = Color
  Principled BSDF      Kd = Base Color, Pm = Metallic, Pr = Roughness, d = Alpha,
                       Ke = Emission Color x Strength; Transmission >= 0.5 -> glass
                       (illum 7, Ni = IOR, Tf = Base Color)
  Mix(Transparent, X)  X with d = the mix weight of X (exact)
  Add(Emission, X)     X with Ke added (exact)

Roughness: Cycles and we both use alpha = roughness^2.
"""

import os
import shutil
import struct
import zlib

import numpy as np

from .convert import rounded

WHITE = [1.0, 1.0, 1.0]
BLENDER_DEFAULT = {"Kd": [0.8, 0.8, 0.8]}  # Cycles renders objects without a material grey diffuse


def _rgb(socket):
    return [float(x) for x in list(socket.default_value)[:3]]


def _follow(socket):
    """The node feeding a socket, through reroutes; None when unlinked."""
    while socket.is_linked:
        node = socket.links[0].from_node
        if node.type == "REROUTE":
            socket = node.inputs[0]
            continue
        return node
    return None


class MaterialExporter:
    def __init__(self, folder, report):
        self.folder = folder
        self.report = report
        self.textures = {}  # image name -> file name beside the MTL

    # ---- inputs --------------------------------------------------------
    def color(self, socket, where, entry, texture_ok=True):
        node = _follow(socket)
        if node is None:
            return _rgb(socket)
        if node.type == "TEX_IMAGE" and texture_ok and node.image is not None:
            entry["map_Kd"] = self.texture(node, where)
            return WHITE
        self.report.warn(where, f"{socket.name!r} is driven by a {node.bl_idname} node; its unlinked value "
                         f"{rounded(_rgb(socket), 3)} used")
        return _rgb(socket)

    def value(self, node, name, where):
        socket = node.inputs[name]
        if _follow(socket) is not None:
            self.report.warn(where, f"{name!r} is driven by a node; its unlinked value {socket.default_value:g} used")
        return float(socket.default_value)

    # ---- image textures ------------------------------------------------
    def texture(self, node, where):
        image = node.image
        if image.name in self.textures:
            return self.textures[image.name]
        if _follow(node.inputs["Vector"]) is not None:
            self.report.warn(where, f"texture {image.name!r}: the Vector input (mapping) is ignored; the mesh's "
                             "active UV map is used")
        if node.interpolation not in ("Linear",):
            self.report.warn(where, f"texture {image.name!r}: {node.interpolation} interpolation rendered bilinear")
        if node.extension != "REPEAT":
            self.report.warn(where, f"texture {image.name!r}: extension {node.extension} rendered as REPEAT")
        if node.projection != "FLAT":
            self.report.warn(where, f"texture {image.name!r}: {node.projection} projection ignored (UVs used)")
        colorspace = image.colorspace_settings.name
        linear_data = colorspace in ("Non-Color", "Linear", "Linear Rec.709", "Linear CIE-XYZ E", "Raw", "Linear FilmLight E-Gamut")
        source = bpy_abspath(image)
        stem = os.path.splitext(os.path.basename(source or image.name))[0] or "texture"
        ext = os.path.splitext(source or "")[1].lower()
        # Names already written, and the source itself: an export into the
        # folder that holds the texture must not overwrite it.
        taken = set(self.textures.values())
        if source and os.path.dirname(source) == os.path.normpath(self.folder):
            taken.add(os.path.basename(source))
        # Our renderer reads texels as linear values / 255 (no sRGB decoding,
        # SCENE_FORMAT.md "Lookup"), while Cycles decodes an sRGB image. A file
        # Blender reads as data is copied as it is; any other is decoded the way
        # Blender does and written as a linear 8-bit PNG.
        if (linear_data and not image.is_float and source and os.path.isfile(source)
                and ext in (".png", ".jpg", ".jpeg", ".ppm") and image.packed_file is None):
            name = _unique(stem + ext, taken)
            shutil.copyfile(source, os.path.join(self.folder, name))
        else:
            name = _unique(stem + ("_linear.png" if not linear_data and not image.is_float else ".png"), taken)
            pixels = _image_pixels(image)
            if not image.is_float and not linear_data:
                if colorspace != "sRGB":
                    self.report.warn(where, f"texture {image.name!r}: colour space {colorspace!r} decoded as sRGB")
                pixels = _srgb_to_linear(pixels)
                self.report.warn(where, f"texture {image.name!r}: sRGB decoded and stored linear in 8 bits as {name} "
                                 "(our renderer does not decode sRGB; dark tones may band)")
            elif image.is_float and pixels.max() > 1:
                self.report.warn(where, f"texture {image.name!r}: HDR values above 1 clamped in the 8-bit copy")
            _write_png(os.path.join(self.folder, name), pixels)
        self.textures[image.name] = name
        return name

    # ---- shaders -------------------------------------------------------
    def export(self, material):
        """An MTL entry (dict of MTL keys) for a Blender material (None: default)."""
        if material is None:
            return dict(BLENDER_DEFAULT), False
        where = f"material {material.name!r}"
        if not material.use_nodes or material.node_tree is None:
            return {"Kd": rounded(list(material.diffuse_color)[:3])}, False
        tree = material.node_tree
        outputs = [n for n in tree.nodes if n.type == "OUTPUT_MATERIAL" and n.is_active_output
                   and n.target in ("ALL", "CYCLES")] or [n for n in tree.nodes if n.type == "OUTPUT_MATERIAL"]
        if not outputs:
            self.report.warn(where, "no Material Output node: black")
            return {"Kd": [0.0, 0.0, 0.0]}, False
        out = outputs[0]
        if out.inputs["Volume"].is_linked:
            self.report.warn(where, "volume shader ignored")
        if out.inputs["Displacement"].is_linked:
            self.report.warn(where, "displacement ignored")
        entry = {}
        self.shader(_follow(out.inputs["Surface"]), where, entry)
        emissive = "Ke" in entry and max(entry["Ke"]) > 0
        return entry, emissive

    def shader(self, node, where, entry):
        if node is None:
            entry["Kd"] = [0.0, 0.0, 0.0]  # Cycles: no surface shader renders black
            return
        kind = node.type
        if kind == "BSDF_PRINCIPLED":
            self.principled(node, where, entry)
        elif kind == "BSDF_DIFFUSE":
            entry["Kd"] = self.color(node.inputs["Color"], where, entry)
            if self.value(node, "Roughness", where) > 0:
                self.report.warn(where, "Diffuse roughness (Oren-Nayar) rendered Lambertian")
        elif kind in ("BSDF_GLOSSY", "BSDF_ANISOTROPIC"):
            color = self.color(node.inputs["Color"], where, entry)
            entry.update(Kd=color, Pm=1.0, Pr=self.value(node, "Roughness", where))
            self.distribution(node, where, entry["Pr"])
            if min(color) < 0.999 and "map_Kd" not in entry:
                self.report.warn(where, "Glossy colour used as a Schlick F0: it tends to white at grazing "
                                 "angles (Cycles' Glossy BSDF keeps the colour)")
            if "Anisotropy" in node.inputs and abs(self.value(node, "Anisotropy", where)) > 0:
                self.report.warn(where, "anisotropy ignored")
        elif kind in ("BSDF_GLASS", "BSDF_REFRACTION"):
            tint = self.color(node.inputs["Color"], where, entry, texture_ok=False)
            entry.update(Kd=[0.0, 0.0, 0.0], illum=7, Ni=self.value(node, "IOR", where), Tf=tint)
            roughness = self.value(node, "Roughness", where)
            if roughness > 0:
                entry["Pr"] = roughness
            self.distribution(node, where, roughness)
            if kind == "BSDF_REFRACTION":
                self.report.warn(where, "Refraction BSDF exported as glass (Fresnel reflection added)")
            elif min(tint) < 0.999:
                self.report.warn(where, "glass colour tints the refraction only (Cycles tints the reflection too)")
        elif kind == "EMISSION":
            color = self.color(node.inputs["Color"], where, entry, texture_ok=False)
            strength = self.value(node, "Strength", where)
            entry.update(Kd=[0.0, 0.0, 0.0], Ke=[c * strength for c in color])
        elif kind == "BSDF_TRANSPARENT":
            entry.update(Kd=[0.0, 0.0, 0.0], d=0.0, Tf=self.color(node.inputs["Color"], where, entry, texture_ok=False))
        elif kind == "MIX_SHADER":
            self.mix(node, where, entry)
        elif kind == "ADD_SHADER":
            a, b = _follow(node.inputs[0]), _follow(node.inputs[1])
            if b is not None and b.type == "EMISSION":
                a, b = b, a
            if a is not None and a.type == "EMISSION":
                self.shader(b, where, entry)
                extra = {}
                self.shader(a, where, extra)
                entry["Ke"] = [x + y for x, y in zip(entry.get("Ke", [0, 0, 0]), extra["Ke"])]
            else:
                self.report.warn(where, "Add Shader of two BSDFs: only the first is exported")
                self.shader(a, where, entry)
        else:
            self.report.warn(where, f"shader node {node.bl_idname} not supported: grey diffuse")
            entry["Kd"] = [0.8, 0.8, 0.8]

    def mix(self, node, where, entry):
        fac_socket = node.inputs[0]
        fac = float(fac_socket.default_value)
        if _follow(fac_socket) is not None:
            self.report.warn(where, f"Mix Shader factor driven by a node; its value {fac:g} used")
        a, b = _follow(node.inputs[1]), _follow(node.inputs[2])
        if a is not None and a.type == "BSDF_TRANSPARENT" and (b is None or b.type != "BSDF_TRANSPARENT"):
            a, b, fac = b, a, 1 - fac  # transparent second: weight of the other is 1 - fac
        elif not (b is not None and b.type == "BSDF_TRANSPARENT"):
            keep = b if fac >= 0.5 else a
            self.report.warn(where, f"Mix Shader (factor {fac:g}) exported as its larger input only "
                             f"({keep.bl_idname if keep else 'nothing'})")
            self.shader(keep, where, entry)
            return
        # Mix(X, Transparent, fac): X with weight 1 - fac, light passes the rest.
        self.shader(a, where, entry)
        entry["d"] = entry.get("d", 1.0) * (1 - fac)
        tint = _rgb(b.inputs["Color"])
        if min(tint) < 0.999:
            entry["Tf"] = tint

    def principled(self, node, where, entry):
        base = self.color(node.inputs["Base Color"], where, entry)
        metallic = self.value(node, "Metallic", where)
        roughness = self.value(node, "Roughness", where)
        ior = self.value(node, "IOR", where)
        alpha = self.value(node, "Alpha", where)
        transmission = self.value(node, "Transmission Weight", where)
        strength = self.value(node, "Emission Strength", where)
        emission = self.color(node.inputs["Emission Color"], where, entry, texture_ok=False)
        for name, label in (("Subsurface Weight", "subsurface"), ("Coat Weight", "coat"), ("Sheen Weight", "sheen"),
                            ("Anisotropic", "anisotropy"), ("Thin Film Thickness", "thin film"),
                            ("Diffuse Roughness", "diffuse roughness")):
            if name in node.inputs and self.value(node, name, where) > 0:
                self.report.warn(where, f"Principled {label} ignored")
        if _follow(node.inputs["Normal"]) is not None:
            self.report.warn(where, "normal/bump map ignored")
        if metallic > 0 and min(_rgb(node.inputs["Specular Tint"])) < 0.999:
            self.report.warn(where, "metallic Specular Tint (F82) ignored: plain Schlick Fresnel")
        if transmission >= 0.5:
            if transmission < 1:
                self.report.warn(where, f"Transmission {transmission:g} rounded to 1 (glass)")
            if "map_Kd" in entry:
                self.report.warn(where, "texture on a transmissive Base Color ignored (no textured tint)")
                del entry["map_Kd"]
                base = _rgb(node.inputs["Base Color"])
            entry.update(Kd=[0.0, 0.0, 0.0], illum=7, Ni=ior, Tf=base)
            if roughness > 0:
                entry["Pr"] = roughness
            self.distribution(node, where, roughness)
        else:
            if transmission > 0:
                self.report.warn(where, f"Transmission {transmission:g} rounded to 0 (opaque)")
            entry.update(Kd=base, Pr=roughness, Pm=metallic)
            level = self.value(node, "Specular IOR Level", where)
            if metallic < 1 and level > 0:
                f0 = ((ior - 1) / (ior + 1)) ** 2 * 2 * level
                self.report.warn(where, f"dielectric specular layer (F0 {f0:.3g}) dropped: the non-metallic part is "
                                 "Lambertian (our MTL diffuse + Ks would add energy, not layer it)")
            if metallic > 0:
                self.distribution(node, where, roughness)
        if alpha < 1:
            entry["d"] = alpha
        if strength > 0 and max(emission) > 0:
            entry["Ke"] = [c * strength for c in emission]

    def distribution(self, node, where, roughness):
        d = getattr(node, "distribution", "GGX")
        if roughness <= 0 or d == "GGX":
            return
        if d == "MULTI_GGX":
            self.report.warn(where, "multiscatter GGX rendered single-scatter GGX (slightly darker when rough; "
                             "choose GGX in Blender for an exact match)")
        else:
            self.report.warn(where, f"{d} microfacet distribution rendered as GGX")


def bpy_abspath(image):
    if image.source != "FILE" or not image.filepath:
        return None
    import bpy
    return os.path.normpath(bpy.path.abspath(image.filepath, library=image.library))


def _unique(name, taken):
    stem, ext = os.path.splitext(name)
    out, n = name, 1
    while out in taken:
        n += 1
        out = f"{stem}.{n}{ext}"
    return out


def _image_pixels(image):
    """RGB float array, top row first, as Blender holds the buffer (bytes / 255
    for 8-bit images, no colour transform)."""
    w, h = image.size
    if w == 0 or h == 0:
        raise ValueError(f"image {image.name!r} has no pixels (missing file?)")
    buf = np.empty(w * h * 4, dtype=np.float32)
    image.pixels.foreach_get(buf)
    return buf.reshape(h, w, 4)[::-1, :, :3]


def _srgb_to_linear(c):
    c = np.clip(c, 0, 1)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _write_png(path, rgb):
    """8-bit RGB PNG (values in [0, 1], top row first), written without Blender
    so that no colour management touches the values."""
    data = np.clip(np.rint(np.asarray(rgb) * 255), 0, 255).astype(np.uint8)
    h, w = data.shape[:2]
    raw = b"".join(b"\x00" + data[y].tobytes() for y in range(h))

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
