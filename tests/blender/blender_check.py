"""Opens fishmodel's .glb files in Blender (the `bpy` module from PyPI) the way an artist would, and checks them.

For each file:
  1. Blender's own glTF importer loads it.
  2. Every mesh object (body, each fin solid and twin, the eyes): 0 non-manifold edges (bmesh: an edge not shared
     by exactly two faces) and 0 coincident duplicate faces (two faces whose corners coincide within 1e-6 of the
     model's size), per object and over the whole scene.
  3. `fishmodel render FILE --view three-quarter --size WxH` renders it in the project's renderer and prints its
     camera; Cycles (CPU, 16 samples) renders the same camera, lit by a grey world and a sun. Of the model's
     pixels (Cycles alpha > 0.5) whose base colour (the diffuse colour pass) is not dark (max channel > 0.1), fewer
     than 1 % may be near-black (max channel < 0.05): faces that a path tracer shades black (the coincident double
     layers of old flat fins) show up as exactly that.
  4. The viewer convention: the body length_m (0.3 m) long along Blender's Y, centred, snout at -Y, a dorsal
     fin above (+Z).
  5. A round trip through Blender (import, export with Include > Custom Properties): `fishmodel render` of the
     re-export draws exactly the original's pixels (silhouette and textured side view), the Khronos validator gives
     it 0 errors and 0 warnings and `fishmodel db add` takes it; a re-export without custom properties, or with the
     body edited in Blender, is refused (exit 65, one line saying why).
  6. The silhouettes (alpha) of the two renders agree: IoU >= 0.9 (same camera; they differ by antialiasing, the
     texture's alpha cut at the fins' rims and Cycles' sampling noise).
Prints one line per file and the figures; exit status 0 when every check passed, 1 otherwise, 77 (CTest's
SKIP_RETURN_CODE) with a SKIPPED line when this Python has no bpy module.

  python blender_check.py --fishmodel PATH --work DIR [--size WxH] [--report-only] [--json OUT] FILE.glb|DIR [...]
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time

try:
    import bpy
    import bmesh
    import numpy as np
    from mathutils import Matrix, Vector
except ImportError as e:  # the package is not installed for this Python
    print(f"SKIPPED: Blender's bpy module is not available for {sys.executable} ({e}); "
          "tools/setup.sh --tests installs it into tests/blender/.venv", flush=True)
    sys.exit(77)

NEAR_BLACK = 0.05         # max RGB channel of a near-black pixel (display-referred, Standard view transform)
BRIGHT_BASE = 0.1         # max channel of the diffuse colour pass above which the base colour is "not dark"
MAX_NEAR_BLACK = 0.01     # fraction of the model's pixels
MIN_SILHOUETTE_IOU = 0.9
COINCIDENT_TOLERANCE = 1e-6  # metres in the viewer frame (a fish is length_m long, default 0.3 m)


def json_length_m(path):
    """params.length_m of a fishmodel .glb (absent: the default 0.3 m)."""
    with open(path, 'rb') as f:
        data = f.read()
    n = int.from_bytes(data[12:16], 'little')
    doc = json.loads(data[20:20 + n])
    return float(doc['asset']['extras']['fishmodel']['params'].get('length_m', 0.3))


def reset_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def mesh_objects():
    return [o for o in bpy.context.scene.objects if o.type == 'MESH']


def non_manifold_edges(obj):
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    count = sum(1 for e in bm.edges if not e.is_manifold)
    bm.free()
    return count


def face_keys(obj, quantum):
    m = obj.matrix_world
    verts = [m @ v.co for v in obj.data.vertices]
    keys = []
    for f in obj.data.polygons:
        corners = sorted(tuple(round(c / quantum) for c in verts[i]) for i in f.vertices)
        keys.append(tuple(corners))
    return keys


def duplicates(keys):
    seen = {}
    for k in keys:
        seen[k] = seen.get(k, 0) + 1
    return sum(n * (n - 1) // 2 for n in seen.values())


def to_blender(obj, p):
    """A point of the meshes' POSITION frame (the model's world: photo pixels, y up) in Blender's world."""
    return obj.matrix_world @ Vector((p[0], -p[2], p[1]))


def set_camera(body, cam_json, width, height):
    eye = to_blender(body, cam_json['eye'])
    target = to_blender(body, cam_json['target'])
    up_end = to_blender(body, [cam_json['target'][i] + cam_json['up'][i] for i in range(3)])
    forward = (target - eye).normalized()
    up = (up_end - target).normalized()
    right = forward.cross(up).normalized()
    up = right.cross(forward).normalized()
    cam_data = bpy.data.cameras.new('camera')
    cam_data.sensor_fit = 'VERTICAL'
    fov = math.radians(cam_json['fov_y_degrees'])
    if cam_json.get('perspective', True):
        cam_data.type = 'PERSP'
        cam_data.angle_y = fov
    else:
        cam_data.type = 'ORTHO'
        cam_data.ortho_scale = 2.0 * (target - eye).length * math.tan(0.5 * fov) * max(1.0, width / height)
    distance = (target - eye).length
    cam_data.clip_start = distance * 1e-3
    cam_data.clip_end = distance * 1e3
    cam = bpy.data.objects.new('camera', cam_data)
    rot = Matrix((right, up, -forward)).transposed()
    cam.matrix_world = Matrix.Translation(eye) @ rot.to_4x4()
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.scene.camera = cam
    # A sun from above the camera's left shoulder.
    sun_data = bpy.data.lights.new('sun', 'SUN')
    sun_data.energy = 3.0
    sun = bpy.data.objects.new('sun', sun_data)
    travel = (forward + 0.5 * right - 0.8 * up).normalized()  # the direction the light travels
    z = -travel  # a sun shines along its local -Z
    x = (right - right.dot(z) * z).normalized()
    sun.matrix_world = Matrix((x, z.cross(x), z)).transposed().to_4x4()
    bpy.context.scene.collection.objects.link(sun)


def load_pixels(path):
    img = bpy.data.images.load(path, check_existing=False)
    w, h = img.size
    buf = np.empty(w * h * 4, dtype=np.float32)
    img.pixels.foreach_get(buf)
    bpy.data.images.remove(img)
    return buf.reshape(h, w, 4)[::-1]  # top row first


def cycles_render(workdir, stem, width, height):
    scene = bpy.context.scene
    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.cycles.samples = 16
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    scene.render.resolution_x = width
    scene.render.resolution_y = height
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.view_settings.view_transform = 'Standard'
    scene.view_settings.look = 'None'
    world = bpy.data.worlds.new('world')
    world.use_nodes = True
    bg = world.node_tree.nodes['Background']
    bg.inputs[0].default_value = (0.5, 0.5, 0.5, 1.0)
    bg.inputs[1].default_value = 1.0
    scene.world = world
    scene.view_layers[0].use_pass_diffuse_color = True
    scene.use_nodes = True
    scene.render.use_compositing = True
    tree = scene.node_tree
    for n in list(tree.nodes):
        tree.nodes.remove(n)
    layers = tree.nodes.new('CompositorNodeRLayers')
    out = tree.nodes.new('CompositorNodeOutputFile')
    out.base_path = workdir
    out.format.file_format = 'PNG'
    out.format.color_mode = 'RGBA'
    out.format.color_depth = '8'
    out.file_slots.clear()
    out.file_slots.new(stem + '_cycles_')
    out.file_slots.new(stem + '_diffcol_')
    tree.links.new(layers.outputs['Image'], out.inputs[0])
    tree.links.new(layers.outputs['DiffCol'], out.inputs[1])
    scene.frame_current = 1
    bpy.ops.render.render(write_still=False)
    combined = load_pixels(os.path.join(workdir, stem + '_cycles_0001.png'))
    diffcol = load_pixels(os.path.join(workdir, stem + '_diffcol_0001.png'))
    return combined, diffcol


def fishmodel_run(args, argv):
    return subprocess.run([args.fishmodel] + argv, capture_output=True, text=True,
                          env={k: v for k, v in os.environ.items() if k not in ('DISPLAY', 'WAYLAND_DISPLAY')})


def round_trip(path, args, stem, problem, result):
    """Blender's import and export, as an artist who opens the model and saves it again: with Include > Custom
    Properties (export_extras) the parameters come back (in the scene's extras) and fishmodel renders the re-export
    exactly as the original and adds it to a database; without them, or with the body edited in Blender, fishmodel
    refuses the file with a message that says why."""
    def export(name, extras, edit=None):
        reset_scene()
        bpy.ops.import_scene.gltf(filepath=path)
        if edit:
            edit()
        out = os.path.join(args.work, f'{stem}_{name}.glb')
        bpy.ops.export_scene.gltf(filepath=out, export_format='GLB', export_extras=extras)
        return out

    kept = export('blender', True)
    # The Khronos validator on Blender's re-export: 0 errors, 0 warnings (our extras must not make it invalid).
    node = shutil.which('node')
    validator = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'io', 'gltf_validate.mjs')
    if not node:
        problem('node not found: cannot validate the Blender re-export')
    else:
        v = subprocess.run([node, validator, '--no-warnings', kept], capture_output=True, text=True)
        if v.returncode != 0:
            problem(f'the Khronos validator refuses the Blender re-export: {(v.stdout + v.stderr).strip()[-400:]}')
    # The silhouette (the shape came back) and the textured side view (each part's texture came back, found by name
    # after Blender reordered the images): the same pixels as the original's.
    identical = True
    for kind, extra in (('sil', ['--silhouette']), ('colour', [])):
        renders = []
        for f in (path, kept):
            png = os.path.join(args.work, f'{stem}_{os.path.basename(f)}_{kind}.png')
            r = fishmodel_run(args, ['render', f, '-o', png] + extra)
            if r.returncode != 0:
                problem(f'fishmodel render of {os.path.basename(f)} failed ({r.returncode}): {r.stderr.strip()}')
                return
            renders.append(load_pixels(png))
        if renders[0].shape != renders[1].shape or not (renders[0] == renders[1]).all():
            identical = False
            problem(f'the Blender re-export renders differently from the original ({kind})')
    result['round_trip_identical'] = identical
    db = os.path.join(args.work, f'{stem}_db')
    r = fishmodel_run(args, ['db', 'add', kept, '--db', db])
    if r.returncode != 0:
        problem(f'fishmodel db add of the Blender re-export failed ({r.returncode}): {r.stderr.strip()}')

    def refused(f, needle, what):
        r = fishmodel_run(args, ['render', f, '-o', os.path.join(args.work, f'{stem}_refused.png')])
        if r.returncode != 65 or needle not in r.stderr or r.stderr.count('\n') != 1:
            problem(f'{what}: expected exit 65 with one line containing "{needle}", got {r.returncode}: '
                    f'{r.stderr.strip()}')

    refused(export('no_extras', False), 'Custom Properties', 'a re-export without custom properties')

    def stretch_body():
        body = bpy.data.objects['body']
        for v in body.data.vertices:
            v.co.x *= 1.05
    refused(export('edited', True, stretch_body), 'edited in another program', 'a re-export with the body edited')


def check(path, args, width, height):
    stem = os.path.splitext(os.path.basename(path))[0]
    result = {'file': path, 'ok': True, 'problems': []}

    def problem(msg):
        result['ok'] = False
        result['problems'].append(msg)

    ours_png = os.path.join(args.work, stem + '_fishmodel.png')
    run = subprocess.run([args.fishmodel, 'render', path, '-o', ours_png, '--view', 'three-quarter', '--size',
                          f'{width}x{height}'], capture_output=True, text=True,
                         env={k: v for k, v in os.environ.items() if k not in ('DISPLAY', 'WAYLAND_DISPLAY')})
    if run.returncode != 0:
        problem(f'fishmodel render failed ({run.returncode}): {run.stderr.strip()}')
        return result
    camera = json.loads(run.stdout)['camera']

    reset_scene()
    bpy.ops.import_scene.gltf(filepath=path)
    objects = mesh_objects()
    names = sorted(o.name for o in objects)
    result['objects'] = names
    body = next((o for o in objects if o.name.startswith('body')), None)
    if body is None:
        problem('no body mesh after import')
        return result
    all_keys = []
    nm_total = 0
    for o in objects:
        nm = non_manifold_edges(o)
        nm_total += nm
        if nm:
            problem(f'{o.name}: {nm} non-manifold edges')
        keys = face_keys(o, COINCIDENT_TOLERANCE * 2.0)
        d = duplicates(keys)
        if d:
            problem(f'{o.name}: {d} coincident duplicate faces')
        all_keys += keys
    scene_dups = duplicates(all_keys)
    if scene_dups:
        problem(f'{scene_dups} coincident duplicate faces across the scene')
    result['non_manifold_edges'] = nm_total
    result['coincident_faces'] = scene_dups

    # The viewer convention (glTF +Y up, snout towards +Z; Blender's importer makes that +Z up, snout towards -Y):
    # the body is the file's length_m (default 0.3 m) from tail to snout apex along Y, centred, the snout apex (the
    # body mesh's last vertex) in front (-Y), a dorsal fin above the axis.
    length = json_length_m(path)
    body_world = [body.matrix_world @ v.co for v in body.data.vertices]
    ys = [v.y for v in body_world]
    result['length_y'] = round(max(ys) - min(ys), 4)
    if abs((max(ys) - min(ys)) - length) > 0.01 * length or abs(max(ys) + min(ys)) > 0.01 * length:
        problem(f'body spans y {min(ys):.4f}..{max(ys):.4f} m, expected +-{0.5 * length:.4f} (length_m {length})')
    snout = body_world[-1]
    if not snout.y < -0.45 * length:
        problem(f'the snout apex is at y = {snout.y:.4f} m, expected in front (-Y, about {-0.5 * length:.4f})')
    dorsal = next((o for o in objects if o.name.startswith('dorsal')), None)
    if dorsal is not None:
        c = sum((dorsal.matrix_world @ v.co for v in dorsal.data.vertices), Vector()) / len(dorsal.data.vertices)
        if not c.z > 0.0:
            problem(f'the dorsal fin is below the axis (centroid z = {c.z:.4f} m)')

    round_trip(path, args, stem, problem, result)
    reset_scene()
    bpy.ops.import_scene.gltf(filepath=path)
    body = next(o for o in mesh_objects() if o.name.startswith('body'))

    set_camera(body, camera, width, height)
    t0 = time.time()
    combined, diffcol = cycles_render(args.work, stem, width, height)
    result['cycles_seconds'] = round(time.time() - t0, 2)
    model = combined[..., 3] > 0.5
    near_black = combined[..., :3].max(axis=2) < NEAR_BLACK
    bright_base = diffcol[..., :3].max(axis=2) > BRIGHT_BASE
    bad = model & near_black & bright_base
    result['model_px'] = int(model.sum())
    result['near_black_px'] = int(bad.sum())
    result['near_black_percent'] = 100.0 * bad.sum() / max(1, model.sum())
    if result['near_black_percent'] >= 100.0 * MAX_NEAR_BLACK:
        problem(f"{result['near_black_percent']:.2f} % of the model's pixels are near-black in Cycles")

    ours = load_pixels(ours_png)
    ours_mask = ours[..., 3] > 0.5
    inter = (ours_mask & model).sum()
    union = (ours_mask | model).sum()
    result['silhouette_iou'] = float(inter / union) if union else 1.0
    if result['silhouette_iou'] < MIN_SILHOUETTE_IOU:
        problem(f"silhouette IoU of the Cycles and fishmodel renders is {result['silhouette_iou']:.3f}")
    return result


def main():
    argv = sys.argv[sys.argv.index('--') + 1:] if '--' in sys.argv else sys.argv[1:]
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--fishmodel', required=True)
    ap.add_argument('--work', required=True, help='folder for the renders')
    ap.add_argument('--size', default='320x200')
    ap.add_argument('--report-only', action='store_true', help='print the figures, exit 0 whatever they are')
    ap.add_argument('--json', help='write the figures here')
    ap.add_argument('--morph', help='a morph-target export (fishmodel blend --morph) to import too')
    ap.add_argument('--morph-names', help='its targets, comma-separated, in order')
    ap.add_argument('files', nargs='+', help='.glb files, or folders of them')
    args = ap.parse_args(argv)
    files = []
    for f in args.files:
        files += sorted(os.path.join(f, n) for n in os.listdir(f) if n.endswith('.glb')) if os.path.isdir(f) else [f]
    if not files:
        print('blender_check: no .glb files given', flush=True)
        return 1
    width, height = (int(v) for v in args.size.split('x'))
    os.makedirs(args.work, exist_ok=True)
    print(f'Blender {bpy.app.version_string} (bpy from {os.path.dirname(bpy.__file__)})', flush=True)
    results = []
    for path in files:
        r = check(path, args, width, height)
        results.append(r)
        figures = (f"non-manifold {r.get('non_manifold_edges', '-')}, coincident {r.get('coincident_faces', '-')}, "
                   f"near-black {r.get('near_black_px', '-')} of {r.get('model_px', '-')} px "
                   f"({r.get('near_black_percent', float('nan')):.3f} %), "
                   f"silhouette IoU {r.get('silhouette_iou', float('nan')):.4f}, "
                   f"length along Y {r.get('length_y', '-')} m, "
                   f"Blender round trip {'identical' if r.get('round_trip_identical') else 'DIFFERS'}, "
                   f"Cycles {r.get('cycles_seconds', '-')} s")
        print(f"{'PASS' if r['ok'] else 'FAIL'} {os.path.basename(path)}: {figures}", flush=True)
        for p in r['problems']:
            print(f'    {p}', flush=True)
    if args.morph:
        # Blender's importer turns the morph targets into shape keys named from mesh.extras.targetNames, with the
        # default weights as their values; the body stays a closed solid.
        reset_scene()
        bpy.ops.import_scene.gltf(filepath=args.morph)
        r = {'file': args.morph, 'ok': True, 'problems': []}
        objs = [o for o in mesh_objects() if o.data.shape_keys]
        if len(objs) != 1:
            r['problems'].append(f'{len(objs)} meshes with shape keys, expected 1')
        else:
            keys = [k.name for k in objs[0].data.shape_keys.key_blocks][1:]  # after "Basis"
            want = args.morph_names.split(',') if args.morph_names else keys
            if keys != want:
                r['problems'].append(f'shape keys {keys}, expected {want}')
            nm = non_manifold_edges(objs[0])
            if nm:
                r['problems'].append(f'{nm} non-manifold edges')
            r['shape_keys'] = keys
        r['ok'] = not r['problems']
        results.append(r)
        print(f"{'PASS' if r['ok'] else 'FAIL'} {os.path.basename(args.morph)}: shape keys "
              f"{', '.join(r.get('shape_keys', []))}", flush=True)
        for p in r['problems']:
            print(f'    {p}', flush=True)
    if args.json:
        with open(args.json, 'w') as f:
            json.dump(results, f, indent=1)
    failed = [r for r in results if not r['ok']]
    if args.report_only:
        return 0
    return 1 if failed else 0


if __name__ == '__main__':
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # bpy 4.2 as a Python module can crash in its own teardown at interpreter exit after a Cycles render (SIGSEGV
    # once the results are printed); leave without running it.
    os._exit(code)
