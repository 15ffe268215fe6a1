"""Blender camera and film settings -> our "camera" object."""

import math

from .convert import ExportError, rounded, to_ours

# Blender's defaults, so that only a change from them is reported.
DEFAULT_CLIPS = ((0.1, 100.0), (0.1, 1000.0))  # a new camera; the startup file's


def vertical_fov(cam, width, height, pixel_aspect):
    """Vertical field of view in degrees, as Blender's sensor fit decides it.

    The sensor size applies to one image dimension: AUTO picks the larger
    one (in displayed size, pixel aspect included) and uses sensor_width for
    it; HORIZONTAL uses sensor_width across; VERTICAL uses sensor_height
    up. The other dimension follows from the aspect ratio.
    """
    aspect = width * pixel_aspect / height  # displayed width / height
    fit = cam.sensor_fit
    if fit == "AUTO":
        fit = "HORIZONTAL" if aspect >= 1 else "VERTICAL"
        sensor = cam.sensor_width
    else:
        sensor = cam.sensor_width if fit == "HORIZONTAL" else cam.sensor_height
    half = sensor / (2.0 * cam.lens)  # tan(half angle) of the fitted dimension
    if fit == "HORIZONTAL":
        half /= aspect
    return math.degrees(2.0 * math.atan(half))


def focus_distance(cam_obj):
    """Distance to the focal plane: Cycles projects the focus object's offset
    onto the view axis (blender/camera.cpp, blender_camera_focal_distance)."""
    dof = cam_obj.data.dof
    if dof.focus_object is not None:
        view = -cam_obj.matrix_world.to_3x3().col[2].normalized()
        offset = dof.focus_object.matrix_world.translation - cam_obj.matrix_world.translation
        return abs(view.dot(offset))
    return dof.focus_distance


def export_camera(scene, report):
    cam_obj = scene.camera
    if cam_obj is None:
        raise ExportError("the scene has no active camera")
    cam = cam_obj.data
    where = f"camera {cam_obj.name!r}"
    if cam.type != "PERSP":
        raise ExportError(f"{where}: {cam.type.lower()} cameras are not supported (perspective only)")

    r = scene.render
    width = max(1, int(r.resolution_x * r.resolution_percentage / 100))
    height = max(1, int(r.resolution_y * r.resolution_percentage / 100))
    pixel_aspect = r.pixel_aspect_x / r.pixel_aspect_y
    if abs(pixel_aspect - 1) > 1e-6:
        report.warn(where, f"pixel aspect {r.pixel_aspect_x:g}:{r.pixel_aspect_y:g} not supported; square pixels, "
                    "the field of view kept vertically")
    if r.use_border:
        report.warn(where, "render region (border) ignored: the whole frame is exported")
    if cam.shift_x or cam.shift_y:
        report.warn(where, f"lens shift ({cam.shift_x:g}, {cam.shift_y:g}) ignored: our camera is centred")
    if not any(abs(cam.clip_start - a) < 1e-6 and abs(cam.clip_end - b) < 1e-3 for a, b in DEFAULT_CLIPS):
        report.warn(where, f"clipping {cam.clip_start:g}..{cam.clip_end:g} ignored: we do not clip")

    # Blender cameras look down their local -Z with +Y up; the matrix may
    # carry a scale, so only directions are taken from it.
    m = cam_obj.matrix_world
    position = m.translation
    forward = -m.to_3x3().col[2].normalized()
    up = m.to_3x3().col[1].normalized()

    out = {
        "type": "pinhole",
        "width": width,
        "height": height,
        "position": rounded(to_ours(position)),
        "lookAt": rounded(to_ours(position + forward)),
        "upVector": rounded(to_ours(up)),
        "fov": float(f"{vertical_fov(cam, width, height, pixel_aspect):.8g}"),
    }

    if cam.dof.use_dof:
        dof = cam.dof
        # Cycles: aperture radius = focal length / (2 f-stop), the focal
        # length in mm read as millimetres of scene units (blender/camera.cpp).
        diameter = cam.lens * 1e-3 / max(dof.aperture_fstop, 1e-5)
        scale = scene.unit_settings.scale_length
        if abs(scale - 1) > 1e-6:
            report.warn(where, f"unit scale {scale:g}: the aperture is still focal length / f-stop in Blender units")
        distance = focus_distance(cam_obj)
        out["type"] = "thinlens"
        out["aperture"] = float(f"{diameter:.6g}")
        out["focusdistance"] = float(f"{max(distance, 1e-6):.6g}")
        out["lookAt"] = rounded(to_ours(position + forward * max(distance, 1e-6)))
        if dof.aperture_blades >= 3:
            report.warn(where, f"{dof.aperture_blades}-blade aperture rendered round")
        if abs(dof.aperture_ratio - 1) > 1e-6:
            report.warn(where, f"anamorphic aperture ratio {dof.aperture_ratio:g} ignored (round lens)")

    out.update(export_film(scene, report))
    return out


def export_film(scene, report):
    """Exposure and view transform -> exposure, tonemapping and gamma."""
    v = scene.view_settings
    out = {"exposure": float(f"{2.0 ** v.exposure:.6g}")}
    where = "colour management"
    transform = v.view_transform
    if transform == "Standard":
        out.update(tonemapping="linear", gamma="srgb")
    elif transform == "Raw":
        out.update(tonemapping="linear", gamma=1)
    elif transform in ("AgX", "Filmic", "Filmic Log", "Khronos PBR Neutral"):
        out.update(tonemapping="aces", gamma="srgb")
        report.warn(where, f"view transform {transform!r} approximated by our ACES fit + sRGB "
                    "(set Standard in Blender for an exact match of the PNG)")
    else:
        out.update(tonemapping="linear", gamma="srgb")
        report.warn(where, f"view transform {transform!r} unknown: Standard (linear + sRGB) used")
    if v.look not in ("None", ""):
        report.warn(where, f"look {v.look!r} ignored")
    if abs(v.gamma - 1) > 1e-6:
        report.warn(where, f"display gamma {v.gamma:g} ignored")
    if v.use_curve_mapping:
        report.warn(where, "curve mapping ignored")
    if scene.display_settings.display_device not in ("sRGB",):
        report.warn(where, f"display device {scene.display_settings.display_device!r} treated as sRGB")
    if scene.render.film_transparent:
        report.warn(where, "transparent film ignored: the background colour is rendered")
    return out
