"""Check that one fabsim frame lands upright and in one place in Blender (default import settings).

Not part of CI: it needs Blender. Run it headless on a run's output folder:

    blender -b --factory-startup --python-exit-code 1 --python tools/check_blender_import.py -- \
        --out out/dam_break --frame 10

It imports surface/surface.NNNN.obj (every OBJ importer this Blender has, with its defaults), the
level set surface/surface.NNNN.vdb (Volume import) and, when written, particles/particles.NNNN.ply,
and compares their world bounding boxes with each other and with the scene's domain, read from
OUT/scene.resolved.json:
  * Blender's own mesh of the VDB's "surface" grid (Volume to Mesh modifier, threshold 0, the
    grid's own voxels) and the OBJ must have the same box within one surface voxel;
  * the OBJ must lie inside the domain seen z-up, as the simulation had it ("upright and in place");
  * the volume object's box (Blender bounds a volume by its grid's leaf nodes, 8 voxels, around
    the narrow band, 3 voxels) must hold the OBJ's with at most 11 voxels to spare per face;
  * the PLY particles must lie inside the volume's box.
Exit code 1 when a check fails (with --python-exit-code 1).
"""

import argparse
import json
import math
import os
import sys

import bpy
from mathutils import Vector


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="check_blender_import.py")
    parser.add_argument("--out", required=True, help="fabsim output folder (holds scene.resolved.json)")
    parser.add_argument("--frame", type=int, default=10)
    return parser.parse_args(argv)


def world_box(obj):
    """Axis-aligned world box of an object's evaluated geometry (volumes need evaluation)."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    corners = [evaluated.matrix_world @ Vector(c) for c in evaluated.bound_box]
    lo = [min(c[a] for c in corners) for a in range(3)]
    hi = [max(c[a] for c in corners) for a in range(3)]
    return lo, hi


def clear_scene():
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)


def new_objects(before):
    return [o for o in bpy.data.objects if o.name not in before]


def import_with(operator, **kwargs):
    before = {o.name for o in bpy.data.objects}
    operator(**kwargs)
    objs = new_objects(before)
    if len(objs) != 1:
        raise RuntimeError("expected one imported object, got %d" % len(objs))
    return objs[0]


def obj_importers():
    """Every OBJ importer of this Blender: the C++ one (3.3+) and the legacy add-on (< 4.0)."""
    found = []
    if "obj_import" in dir(bpy.ops.wm):
        found.append(("wm.obj_import", bpy.ops.wm.obj_import))
    try:
        import addon_utils
        addon_utils.enable("io_scene_obj", default_set=False)
    except Exception:  # the add-on is gone in Blender 4
        pass
    if "obj" in dir(bpy.ops.import_scene):
        found.append(("import_scene.obj", bpy.ops.import_scene.obj))
    return found


def ply_importer():
    if "ply_import" in dir(bpy.ops.wm):  # hasattr is always true on bpy.ops
        return "wm.ply_import", bpy.ops.wm.ply_import
    try:
        import addon_utils
        addon_utils.enable("io_mesh_ply", default_set=False)
    except Exception:
        pass
    return "import_mesh.ply", bpy.ops.import_mesh.ply


def fmt(box):
    lo, hi = box
    return "[%s] .. [%s]" % (", ".join("%.4f" % v for v in lo), ", ".join("%.4f" % v for v in hi))


def main():
    args = parse_args()
    resolved = json.load(open(os.path.join(args.out, "scene.resolved.json")))
    domain_lo, domain_hi = resolved["domain"]["min"], resolved["domain"]["max"]
    extent = max(h - l for l, h in zip(domain_lo, domain_hi))
    domain = resolved["domain"]
    dx = domain["voxel_size"] if "voxel_size" in domain else extent / domain["resolution"]
    refinement = resolved["output"]["surface"]["refinement"]
    up_axis = resolved["output"]["up_axis"]
    voxel = dx / refinement
    name = "%04d" % args.frame
    obj_path = os.path.join(args.out, "surface", "surface.%s.obj" % name)
    vdb_path = os.path.join(args.out, "surface", "surface.%s.vdb" % name)
    ply_path = os.path.join(args.out, "particles", "particles.%s.ply" % name)

    print("fabsim Blender import check: Blender %s, %s, frame %d, output.up_axis \"%s\"" %
          (bpy.app.version_string, args.out, args.frame, up_axis))
    print("domain (scene, z-up): %s, surface voxel %.5f m" % (fmt((domain_lo, domain_hi)), voxel))
    failures = []

    clear_scene()
    volume = import_with(bpy.ops.object.volume_import, filepath=vdb_path,
                         directory=os.path.dirname(vdb_path), files=[{"name": os.path.basename(vdb_path)}])
    volume.data.grids.load()
    grids = [g.name for g in volume.data.grids]
    vdb_box = world_box(volume)
    print("VDB  %-18s %s  grids: %s" % ("object.volume_import", fmt(vdb_box), ", ".join(grids)))
    velocity_grid = getattr(volume.data, "velocity_grid", None)
    if velocity_grid is not None:
        print("     volume velocity grid for motion blur: \"%s\"" % velocity_grid)

    tolerance = 1e-4
    # Blender's own mesh of the grid: a Volume to Mesh modifier on an empty mesh object.
    holder = bpy.data.objects.new("vdb_surface_mesh", bpy.data.meshes.new("vdb_surface_mesh"))
    bpy.context.scene.collection.objects.link(holder)
    modifier = holder.modifiers.new("surface_mesh", "VOLUME_TO_MESH")
    modifier.object = volume
    modifier.grid_name = "surface"
    modifier.threshold = 0.0
    modifier.resolution_mode = "GRID"
    modifier.adaptivity = 0.0
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = holder.evaluated_get(depsgraph)
    meshed = evaluated.to_mesh()
    points = [evaluated.matrix_world @ v.co for v in meshed.vertices]
    if not points:
        raise RuntimeError("Blender's Volume to Mesh gave no vertices for grid \"surface\"")
    vdb_mesh_box = ([min(p[a] for p in points) for a in range(3)], [max(p[a] for p in points) for a in range(3)])
    print("VDB  %-18s %s  %d vertices (Blender's mesh of grid \"surface\")" %
          ("volume to mesh", fmt(vdb_mesh_box), len(points)))
    evaluated.to_mesh_clear()
    bpy.data.objects.remove(holder, do_unlink=True)
    for op_name, operator in obj_importers():
        obj = import_with(operator, filepath=obj_path)
        box = world_box(obj)
        has_normals = obj.data.has_custom_normals
        print("OBJ  %-18s %s  rotation %s deg, custom normals %s" %
              (op_name, fmt(box), tuple(round(math.degrees(r), 1) for r in obj.rotation_euler), has_normals))
        offsets = [box[side][a] - vdb_mesh_box[side][a] for side in range(2) for a in range(3)]
        print("     OBJ box - VDB surface box: largest difference %.2e m (%.3f voxels)" %
              (max(abs(o) for o in offsets), max(abs(o) for o in offsets) / voxel))
        worst = 0.0
        for a, axis in enumerate("xyz"):
            for side in range(2):
                worst = max(worst, abs(box[side][a] - vdb_mesh_box[side][a]))
            if worst > voxel:
                failures.append("%s: OBJ %s range [%.4f, %.4f] differs from the VDB surface's [%.4f, %.4f] by more "
                                "than a voxel" % (op_name, axis, box[0][a], box[1][a], vdb_mesh_box[0][a],
                                                  vdb_mesh_box[1][a]))
            inset_lo = box[0][a] - vdb_box[0][a]
            inset_hi = vdb_box[1][a] - box[1][a]
            if not (-tolerance <= inset_lo <= 11 * voxel and -tolerance <= inset_hi <= 11 * voxel):
                failures.append("%s: OBJ %s range [%.4f, %.4f] is not 0..11 voxels inside the volume's [%.4f, %.4f]" %
                                (op_name, axis, box[0][a], box[1][a], vdb_box[0][a], vdb_box[1][a]))
            if box[0][a] < domain_lo[a] - tolerance or box[1][a] > domain_hi[a] + tolerance:
                failures.append("%s: OBJ %s range [%.4f, %.4f] leaves the domain [%.4f, %.4f]" %
                                (op_name, axis, box[0][a], box[1][a], domain_lo[a], domain_hi[a]))
        bpy.data.objects.remove(obj, do_unlink=True)

    if os.path.exists(ply_path):
        op_name, operator = ply_importer()
        ply = import_with(operator, filepath=ply_path)
        box = world_box(ply)
        print("PLY  %-18s %s  %d points" % (op_name, fmt(box), len(ply.data.vertices)))
        for a, axis in enumerate("xyz"):
            if box[0][a] < vdb_box[0][a] - tolerance or box[1][a] > vdb_box[1][a] + tolerance:
                failures.append("PLY %s range [%.4f, %.4f] is not inside the VDB's [%.4f, %.4f]" %
                                (axis, box[0][a], box[1][a], vdb_box[0][a], vdb_box[1][a]))

    for f in failures:
        print("FAIL " + f)
    print("RESULT: %s" % ("FAIL" if failures else "PASS (OBJ, VDB%s land upright and together)" %
                          (", PLY" if os.path.exists(ply_path) else "")))
    if failures:
        sys.exit(1)


main()
