"""A reference renderer on OpenGL (moderngl on Mesa's llvmpipe): the same view, the same formula.

It draws the Geometry and camera that cg4render's own stages produce, with the Phong
illumination model of `cg4render.shading.light` written in GLSL (per fragment, float32),
back faces culled, into a float RGBA colour buffer of the image's size; `draw` times
clear + draw + finish + readback. Run llvmpipe on one thread with LP_NUM_THREADS=1 set
before the first context is made.

    ctx = create_context()                       # None, with a reason, where GL is missing
    gl = GLReference(ctx, geometry, lights, eye, clip_from_world, width, height)
    seconds, rgb = gl.draw()                     # rgb : (h, w, 3) float32, row 0 at the top

As a whole process (the side-by-side of whole commands in bench_llvmpipe.py): read the
scene and its mesh with cg4render's loader, compute the normals, draw, write a PNG:

    python benchmarks/gl_reference.py scene.yaml out.png
"""

from __future__ import annotations

import time

import numpy as np

# the lights one draw takes: ambient summed into one colour, then directional and point
MAX_LIGHTS = 8

VERTEX_SHADER = """
#version 330
uniform mat4 clip_from_world;
in vec3 in_position;
in vec3 in_normal;
out vec3 position;
out vec3 normal;
void main() {
    position = in_position;
    normal = in_normal;
    gl_Position = clip_from_world * vec4(in_position, 1.0);
}
"""

# I = ka Ia C + sum_l f_att Il [ kd C max(N.L, 0) + ks max(R.V, 0)^n ], specular only
# where N.L > 0, R = 2 (N.L) N - L, f_att = 1 / (a0 + a1 d + a2 d^2) (shading/light.py)
FRAGMENT_SHADER = """
#version 330
#define MAX_LIGHTS MAX_LIGHTS_VALUE
uniform vec3 eye;
uniform vec3 ambient;
uniform vec3 color;
uniform float ka, kd, ks, shininess;
uniform int n_lights;
uniform int light_is_point[MAX_LIGHTS];
uniform vec3 light_vector[MAX_LIGHTS];     // towards the light (directional), or its position
uniform vec3 light_color[MAX_LIGHTS];
uniform vec3 light_attenuation[MAX_LIGHTS];
in vec3 position;
in vec3 normal;
out vec4 frag;
void main() {
    float len_n = length(normal);
    vec3 n = len_n > 0.0 ? normal / len_n : vec3(0.0);
    vec3 v = normalize(eye - position);
    vec3 intensity = ka * ambient * color;
    for (int i = 0; i < n_lights; ++i) {
        vec3 l = light_vector[i];
        float gain = 1.0;
        if (light_is_point[i] == 1) {
            vec3 offset = light_vector[i] - position;
            float d = length(offset);
            l = offset / d;
            vec3 a = light_attenuation[i];
            gain = 1.0 / max(a.x + a.y * d + a.z * d * d, 1e-12);
        }
        float n_dot_l = dot(n, l);
        vec3 term = kd * color * max(n_dot_l, 0.0);
        if (n_dot_l > 0.0 && ks > 0.0) {
            float r_dot_v = clamp(dot(2.0 * n_dot_l * n - l, v), 0.0, 1.0);
            term += ks * pow(r_dot_v, shininess);
        }
        intensity += gain * light_color[i] * term;
    }
    frag = vec4(intensity, 1.0);
}
""".replace("MAX_LIGHTS_VALUE", str(MAX_LIGHTS))


def gl_inputs(scene, meshes, width, height):
    """(Geometry with vertex normals, lights, eye, clip_from_world): cg4render's own stages."""
    from cg4render.geometry.mesh import recentred
    from cg4render.geometry.world import build_geometry
    from cg4render.pipeline.screen import camera_matrices

    scene = recentred(scene, meshes)
    g = build_geometry(scene, meshes, True, np.float64)
    camera, _, clip_from_world = camera_matrices(scene, g.positions, width, height)
    return g, scene.lights, np.asarray(camera.eye), clip_from_world


def create_context():
    """(moderngl context, None), or (None, why not) where moderngl or Mesa's EGL is missing."""
    try:
        import moderngl
    except ImportError as exc:
        return None, f"moderngl is not installed ({exc.name}; pip install -e '.[bench]')"
    try:
        return moderngl.create_standalone_context(backend="egl", require=330), None
    except Exception as exc:   # no libEGL / no Mesa driver: a skipped row, not a failure
        return None, (f"no OpenGL 3.3 context through EGL ({str(exc).splitlines()[0]}); "
                      "apt-get install libegl1 libgl1-mesa-dri libegl-mesa0")


class GLReference:
    """One object's triangles and material, ready to draw with the lights of a scene.

    geometry : cg4render.shading.shader.Geometry (world space, vertex normals set, one
    material); lights : scene lights (ambient, directional, point); eye : (3,);
    clip_from_world : (4, 4).
    """

    def __init__(self, ctx, geometry, lights, eye, clip_from_world, width, height):
        self.ctx, self.width, self.height = ctx, width, height
        self.program = ctx.program(vertex_shader=VERTEX_SHADER, fragment_shader=FRAGMENT_SHADER)
        # a vertex split along a crease is one GL vertex per side (its own normal)
        split = geometry.normal_vertex is not None
        positions = geometry.positions[geometry.normal_vertex] if split else geometry.positions
        faces = geometry.normal_corners if split else geometry.faces
        vertices = np.hstack([positions, geometry.vertex_normals]).astype("f4")
        self.vbo = ctx.buffer(vertices.tobytes())
        self.ibo = ctx.buffer(faces.astype("i4").tobytes())
        self.vao = ctx.vertex_array(self.program, [(self.vbo, "3f 3f", "in_position", "in_normal")],
                                    index_buffer=self.ibo, index_element_size=4)
        self.fbo = ctx.framebuffer(color_attachments=[ctx.texture((width, height), 4, dtype="f4")],
                                   depth_attachment=ctx.depth_renderbuffer((width, height)))
        self._set_uniforms(geometry, lights, eye, clip_from_world)

    def _set_uniforms(self, g, lights, eye, clip_from_world):
        p = self.program
        # GLSL matrices are column-major: send the transpose of the row-major numpy matrix
        p["clip_from_world"].write(np.asarray(clip_from_world, "f4").T.tobytes())
        p["eye"].value = tuple(float(e) for e in eye)
        ambient = sum((np.asarray(l.color) for l in lights if l.type == "ambient"), np.zeros(3))
        p["ambient"].value = tuple(ambient)
        p["color"].value = tuple(float(c) for c in g.material_color[0])
        for name in ("ka", "kd", "ks", "shininess"):
            p[name].value = float(getattr(g, "material_" + name)[0])
        direct = [l for l in lights if l.type != "ambient"]
        if len(direct) > MAX_LIGHTS or any(l.type not in ("directional", "point") or l.flaps
                                           for l in direct):
            raise ValueError("the GL reference takes up to 8 directional and point lights")
        from cg4render.shading.light import unit_direction

        def padded(rows):
            return np.array(rows + [[0.0] * len(rows[0])] * (MAX_LIGHTS - len(rows)), "f4")

        if direct:
            p["n_lights"].value = len(direct)
            p["light_is_point"].write(padded([[int(l.type == "point")] for l in direct])
                                      .astype("i4").tobytes())
            p["light_vector"].write(padded([list(l.position) if l.type == "point"
                                            else list(-unit_direction(l.direction))
                                            for l in direct]).tobytes())
            p["light_color"].write(padded([list(l.color) for l in direct]).tobytes())
            p["light_attenuation"].write(padded([list(l.attenuation) for l in direct]).tobytes())
        else:
            p["n_lights"].value = 0

    def draw(self):
        """(seconds of clear + draw + finish + readback, (h, w, 3) float32 RGB, row 0 at top)."""
        import moderngl

        ctx = self.ctx
        t0 = time.perf_counter()
        self.fbo.use()
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.front_face = "ccw"
        ctx.cull_face = "back"
        self.fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        self.vao.render(moderngl.TRIANGLES)
        ctx.finish()
        data = self.fbo.read(components=4, dtype="f4")
        seconds = time.perf_counter() - t0
        rgba = np.frombuffer(data, np.float32).reshape(self.height, self.width, 4)[::-1]
        return seconds, np.ascontiguousarray(rgba[..., :3]), rgba[..., 3] > 0

    def release(self):
        for thing in (self.vao, self.vbo, self.ibo, self.fbo, self.program):
            thing.release()


def main(argv=None):
    """Render a scene file (one object, directional and point lights) to a PNG with GL."""
    import os
    import sys

    os.environ.setdefault("LP_NUM_THREADS", "1")
    scene_path, output = (argv or sys.argv[1:])[:2]
    from cg4render.geometry.mesh import load_object_mesh
    from cg4render.io.image import write_png
    from cg4render.scene import load_scene

    scene = load_scene(scene_path)
    meshes = [load_object_mesh(o, scene.path) for o in scene.objects]
    width, height = scene.image.width, scene.image.height
    ctx, why = create_context()
    if ctx is None:
        raise SystemExit(why)
    gl = GLReference(ctx, *gl_inputs(scene, meshes, width, height), width, height)
    _, rgb, _ = gl.draw()
    write_png(output, rgb)


if __name__ == "__main__":
    main()
