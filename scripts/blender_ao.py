# Blender's side of scripts/bench_occlusion.sh (Blender 3.4, Cycles on the CPU).
#   blender -b --factory-startup -P scripts/blender_ao.py -- mesh IN.obj OUT.obj
#       splits every edge of IN in three (nine flat triangles each, the same surface)
#   blender -b --factory-startup -P scripts/blender_ao.py -- render IN.obj OUT.png [DIST]
#       renders ambient occlusion alone at 800x600, 32 samples a pixel: an emission
#       shader fed by an AO node with one ray a sample, no bounces, no lights, film
#       transparent; DIST (a fraction of the bounding radius) bounds the rays.
# The camera takes lightwarp's default angles: 30° vertical field of view, azimuth 30°
# towards +x from the front (+z, y up), 20° above, the model about 90 % of the height. It
# frames the model lower than lightwarp does (fandisk: 34 % of the pixels covered against
# 45 %), so Blender casts fewer occlusion rays than lightwarp in this comparison.
import bpy, bmesh, math, sys, time
from mathutils import Matrix, Vector

args = sys.argv[sys.argv.index("--") + 1:]
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o, do_unlink=True)
# No axis conversion: Blender's coordinates are the file's (y up, front +z), as lightwarp's.
bpy.ops.wm.obj_import(filepath=args[1], forward_axis='Y', up_axis='Z')
ob = [o for o in bpy.context.scene.objects if o.type == 'MESH'][0]


def triangles(ob):
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    bmesh.ops.triangulate(bm, faces=bm.faces[:])
    bm.to_mesh(ob.data)
    bm.free()
    return sum(len(p.vertices) - 2 for p in ob.data.polygons)


if args[0] == "mesh":
    triangles(ob)
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    bmesh.ops.subdivide_edges(bm, edges=bm.edges[:], cuts=2, use_grid_fill=True)
    bm.to_mesh(ob.data)
    bm.free()
    print("BENCH triangles", triangles(ob))
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    bpy.ops.wm.obj_export(filepath=args[2], forward_axis='Y', up_axis='Z', export_selected_objects=True,
                          export_normals=False, export_uv=False, export_materials=False, export_triangulated_mesh=True)
    sys.exit(0)

sc = bpy.context.scene
vs = [ob.matrix_world @ v.co for v in ob.data.vertices]
lo = Vector([min(v[i] for v in vs) for i in range(3)])
hi = Vector([max(v[i] for v in vs) for i in range(3)])
centre, radius = (lo + hi) / 2, (hi - lo).length / 2
mat = bpy.data.materials.new("ao")
mat.use_nodes = True
nodes = mat.node_tree.nodes
nodes.clear()
ao = nodes.new('ShaderNodeAmbientOcclusion')
ao.samples, ao.only_local, ao.inside = 1, False, False
ao.inputs['Distance'].default_value = float(args[3]) * radius if len(args) > 3 else 1000.0 * radius
emission = nodes.new('ShaderNodeEmission')
out = nodes.new('ShaderNodeOutputMaterial')
mat.node_tree.links.new(ao.outputs['Color'], emission.inputs['Color'])
mat.node_tree.links.new(emission.outputs['Emission'], out.inputs['Surface'])
ob.data.materials.clear()
ob.data.materials.append(mat)
az, el = math.radians(30), math.radians(20)
forward = -Vector((math.sin(az) * math.cos(el), math.sin(el), math.cos(az) * math.cos(el)))
right = forward.cross(Vector((0, 1, 0))).normalized()
up = right.cross(forward)
w, h, tv = 800, 600, math.tan(math.radians(15))
th = tv * w / h
d = max(max((p - centre).dot(forward) + abs((p - centre).dot(up)) / (0.9 * tv),
            (p - centre).dot(forward) + abs((p - centre).dot(right)) / (0.98 * th)) for p in vs)
camera = bpy.data.cameras.new("camera")
camera.sensor_fit, camera.angle_y = 'VERTICAL', math.radians(30)
cam = bpy.data.objects.new("camera", camera)
sc.collection.objects.link(cam)
sc.camera = cam
cam.location = centre - forward * d
# The camera looks down its −z with its y up: the columns of its rotation.
cam.rotation_euler = Matrix((right, up, -forward)).transposed().to_euler()
r = sc.render
r.engine, r.resolution_x, r.resolution_y, r.resolution_percentage = 'CYCLES', w, h, 100
r.film_transparent, r.filepath = True, args[2]
r.image_settings.file_format, r.image_settings.color_mode = 'PNG', 'RGBA'
cy = sc.cycles
cy.device, cy.samples, cy.use_adaptive_sampling, cy.use_denoising = 'CPU', 32, False, False
cy.max_bounces = cy.diffuse_bounces = cy.glossy_bounces = cy.transmission_bounces = 0
cy.volume_bounces = cy.transparent_max_bounces = 0
sc.world.use_nodes, sc.world.color = False, (0, 0, 0)
t = time.perf_counter()
bpy.ops.render.render(write_still=True)
print("BENCH render %.3f s" % (time.perf_counter() - t))
