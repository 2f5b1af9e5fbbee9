"""Builds the test scene of export_animation_test.sh and saves it to the path after "--".

Objects: "Sheet", a 12 x 12 grid deformed by a Wave modifier (the motion: every frame
differs); "Melting", the same grid whose Decimate modifier's ratio is keyframed (its
topology changes at frame 6, which the exporter must refuse). Frames 1-12.
"""

import sys

import bpy

out = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.frame_start, scene.frame_end = 1, 12

bpy.ops.mesh.primitive_grid_add(x_subdivisions=12, y_subdivisions=12, size=2)
sheet = bpy.context.active_object
sheet.name = "Sheet"
wave = sheet.modifiers.new("wave", "WAVE")
wave.height, wave.width, wave.speed = 0.3, 0.8, 0.1

bpy.ops.mesh.primitive_grid_add(x_subdivisions=12, y_subdivisions=12, size=2, location=(3, 0, 0))
melting = bpy.context.active_object
melting.name = "Melting"
decimate = melting.modifiers.new("decimate", "DECIMATE")
decimate.ratio = 1.0
decimate.keyframe_insert("ratio", frame=5)
decimate.ratio = 0.3
decimate.keyframe_insert("ratio", frame=6)

bpy.ops.wm.save_as_mainfile(filepath=out)
