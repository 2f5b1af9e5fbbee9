"""Exports an animated Blender object as a deforming mesh Gallop reads.

Run headless, with the .blend (or any file Blender imports first) opened by Blender:

    blender --background scene.blend --python export_animation.py -- \
        --object Horse --out horse --format objpc2 [--frames 1-120] [--no-triangulate]

--format objpc2 writes OUT.obj (the triangles, from the first exported frame) and OUT.pc2 (every
frame's vertex positions after modifiers, armatures, shape keys and simulations); --format gltf
writes OUT.glb with Blender's own glTF exporter (the animation baked as morph targets or a skin).
Positions are in the object's world space, in scene units. The object's mesh must keep its vertex
count and faces over the exported frames (a modifier that changes topology, such as a fluid
remesher, is refused naming the frame). Exit status: 0 on success, 1 on an error (the message
names the object and frame), 2 on a usage error.
"""

import argparse
import struct
import sys

import bpy


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="export_animation.py", description=__doc__.split("\n")[0])
    parser.add_argument("--object", required=True, help="name of the object to export")
    parser.add_argument("--out", required=True, help="output path without extension")
    parser.add_argument("--format", choices=["objpc2", "gltf"], default="objpc2")
    parser.add_argument("--frames", help="FIRST-LAST, inclusive (default: the scene's range)")
    parser.add_argument("--no-triangulate", action="store_true",
                        help="objpc2: write polygons as they are (Gallop fans them itself)")
    # Blender passes its own arguments before "--"; the script's come after it.
    return parser.parse_args(argv[argv.index("--") + 1:] if "--" in argv else [])


def frame_range(scene, text):
    if text is None:
        return scene.frame_start, scene.frame_end
    try:
        first, last = (int(v) for v in text.split("-", 1))
    except ValueError:
        raise SystemExit(f"export_animation.py: --frames '{text}' is not FIRST-LAST")
    if last <= first:
        raise SystemExit(f"export_animation.py: --frames '{text}' needs at least 2 frames")
    return first, last


def evaluated_mesh(obj, depsgraph):
    """The object's mesh with every modifier applied, in world space; free with to_mesh_clear."""
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    mesh.transform(evaluated.matrix_world)
    return evaluated, mesh


def faces_of(mesh, triangulate):
    if triangulate:
        mesh.calc_loop_triangles()
        return [tuple(t.vertices) for t in mesh.loop_triangles]
    return [tuple(p.vertices) for p in mesh.polygons]


def export_objpc2(obj, scene, first, last, out, triangulate):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    faces = None
    positions = []
    for frame in range(first, last + 1):
        scene.frame_set(frame)
        evaluated, mesh = evaluated_mesh(obj, depsgraph)
        frame_faces = faces_of(mesh, triangulate)
        if faces is None:
            faces, num_vertices = frame_faces, len(mesh.vertices)
        elif len(mesh.vertices) != num_vertices or frame_faces != faces:
            message = (f"object '{obj.name}' frame {frame}: the mesh has {len(mesh.vertices)} "
                       f"vertices and {len(frame_faces)} faces, frame {first} has "
                       f"{num_vertices} and {len(faces)}; Gallop needs one fixed topology")
            evaluated.to_mesh_clear()
            raise RuntimeError(message)
        positions.append([tuple(v.co) for v in mesh.vertices])
        evaluated.to_mesh_clear()

    with open(out + ".obj", "w", encoding="ascii") as f:
        f.write(f"# {obj.name}, frame {first}, exported for Gallop\n")
        for x, y, z in positions[0]:
            f.write(f"v {x!r} {y!r} {z!r}\n")
        for face in faces:
            f.write("f " + " ".join(str(i + 1) for i in face) + "\n")
    with open(out + ".pc2", "wb") as f:
        # POINTCACHE2: magic, version 1, points, start frame, sample rate, samples (little-endian).
        f.write(struct.pack("<12siiffi", b"POINTCACHE2\0", 1, num_vertices, float(first), 1.0,
                            len(positions)))
        for frame in positions:
            f.write(struct.pack(f"<{3 * num_vertices}f", *(c for v in frame for c in v)))
    print(f"export_animation.py: wrote {out}.obj and {out}.pc2: {len(positions)} frames, "
          f"{num_vertices} vertices, {len(faces)} faces")


def export_gltf(obj, scene, first, last, out):
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    scene.frame_start, scene.frame_end = first, last
    bpy.ops.export_scene.gltf(filepath=out + ".glb", export_format="GLB", use_selection=True,
                              export_animations=True, export_frame_range=True,
                              export_force_sampling=True, export_morph=True, export_skins=True)
    print(f"export_animation.py: wrote {out}.glb: frames {first}-{last}")


def main():
    try:
        args = parse_args(sys.argv)
    except SystemExit as e:
        sys.exit(2 if e.code else 0)
    scene = bpy.context.scene
    obj = bpy.data.objects.get(args.object)
    if obj is None or obj.type != "MESH":
        names = ", ".join(o.name for o in bpy.data.objects if o.type == "MESH") or "none"
        print(f"export_animation.py: no mesh object '{args.object}' (mesh objects: {names})",
              file=sys.stderr)
        sys.exit(1)
    try:
        first, last = frame_range(scene, args.frames)
    except SystemExit as e:
        print(e, file=sys.stderr)
        sys.exit(2)
    try:
        if args.format == "objpc2":
            export_objpc2(obj, scene, first, last, args.out, not args.no_triangulate)
        else:
            export_gltf(obj, scene, first, last, args.out)
    except Exception as e:  # Blender exits 0 after an uncaught exception in a script
        print(f"export_animation.py: {e}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
