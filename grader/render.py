"""Drawing one scene with one program into a float framebuffer, with SHADERed's render state."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import moderngl
import numpy as np
import numpy.typing as npt

from grader.context import GLContext
from grader.scene import Scene

Image = npt.NDArray[np.float32]


@dataclass(frozen=True)
class Frame:
    """A rendered image (H×W×3, top row first, unclamped floats) and its depth (H×W, 1 = background)."""

    color: Image
    depth: Image | None


@lru_cache(maxsize=256)
def scene_matrices(scene: Scene, aspect: float = 1.0) -> dict[str, npt.NDArray[np.float32]]:
    """The transform uniforms of a scene, as float32 row-major matrices."""
    model = scene.model.matrix()
    view = scene.camera.view()
    proj = scene.camera.projection(aspect)
    vp = proj @ view
    out = {"matGeo": model, "matView": view, "matProj": proj, "matVP": vp, "matMVP": vp @ model}
    return {k: v.astype(np.float32) for k, v in out.items()}


class Renderer:
    """Owns the framebuffer and the mesh buffers of one GL context."""

    def __init__(self, gl: GLContext, size: int) -> None:
        self.gl = gl
        self.ctx: moderngl.Context = gl.ctx
        self.size = size
        self.fbo = self.ctx.framebuffer(
            color_attachments=[self.ctx.renderbuffer((size, size), 4, dtype="f4")],
            depth_attachment=self.ctx.depth_renderbuffer((size, size)),
        )
        self._meshes: dict[tuple[object, ...], tuple[moderngl.Buffer, moderngl.Buffer, int]] = {}

    def program(self, vertex: str, fragment: str) -> moderngl.Program:
        """Compile and link; raises moderngl.Error with the driver's log."""
        return self.ctx.program(vertex_shader=vertex, fragment_shader=fragment)

    def _mesh(self, scene: Scene) -> tuple[moderngl.Buffer, moderngl.Buffer, int]:
        key = (scene.mesh_type, scene.mesh_params)
        if key not in self._meshes:
            mesh = scene.build_mesh()
            self._meshes[key] = (self.ctx.buffer(mesh.vertices.tobytes()),
                                 self.ctx.buffer(mesh.indices.tobytes()), mesh.indices.size)
        return self._meshes[key]

    def vertex_array(self, program: moderngl.Program, scene: Scene, position: str | None,
                     normal: str | None) -> moderngl.VertexArray:
        """A vertex array feeding the scene's mesh to the named inputs (absent ones are skipped)."""
        vbo, ibo, _ = self._mesh(scene)
        fmt, names = [], []
        for name in (position, normal):
            fmt.append("3f" if name else "3x4")
            if name:
                names.append(name)
        content = [(vbo, " ".join(fmt), *names)] if names else []
        return self.ctx.vertex_array(program, content, index_buffer=ibo, index_element_size=4)

    def draw(self, vao: moderngl.VertexArray, scene: Scene, with_depth: bool = False) -> Frame:
        """Clear to the scene's background, draw with depth test and back-face culling, read back."""
        self.fbo.use()
        self.ctx.viewport = (0, 0, self.size, self.size)
        self.ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.ctx.depth_func = "<"
        self.ctx.front_face = "ccw"
        self.ctx.cull_face = "back"
        self.fbo.clear(*scene.background, 1.0, depth=1.0)
        vao.render(moderngl.TRIANGLES, vertices=self._mesh(scene)[2])
        raw = self.fbo.read(components=3, dtype="f4")
        color = np.frombuffer(raw, dtype=np.float32).reshape(self.size, self.size, 3)[::-1]
        depth = None
        if with_depth:
            d = self.fbo.read(attachment=-1, components=1, dtype="f4")
            depth = np.frombuffer(d, dtype=np.float32).reshape(self.size, self.size)[::-1]
        return Frame(np.ascontiguousarray(color), None if depth is None else np.ascontiguousarray(depth))
