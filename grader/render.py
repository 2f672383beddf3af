"""Drawing one scene with one program into a float framebuffer, with SHADERed's render state."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import moderngl
import numpy as np
import numpy.typing as npt
from PIL import Image as PILImage

from grader.context import GLContext
from grader.mesh import ATTRIBUTES
from grader.scene import MeshSpec, Scene, mesh_of
from grader.texture import Texture

Image = npt.NDArray[np.float32]
_GL_RGBA8 = 0x8058
_GL_SRGB8_ALPHA8 = 0x8C43


@dataclass(frozen=True)
class Frame:
    """A rendered image (H×W×3, top row first, unclamped floats) and its depth (H×W, 1 = background)."""

    color: Image
    depth: Image | None


@lru_cache(maxsize=256)
def scene_matrices(scene: Scene, aspect: float = 1.0, index: int = 0) -> dict[str, npt.NDArray[np.float32]]:
    """The transform uniforms of a scene's object ``index``, as float32 row-major matrices; the normal
    matrices are the inverse transpose of the upper 3×3 of model (world space) and of view·model."""
    model = scene.objects[index].model.matrix()
    view = scene.camera.view()
    proj = scene.camera.projection(aspect)
    vp = proj @ view
    mv = view @ model
    out = {"matGeo": model, "matView": view, "matProj": proj, "matVP": vp, "matMVP": vp @ model, "matMV": mv,
           "matNormal": np.linalg.inv(model[:3, :3]).T, "matNormalView": np.linalg.inv(mv[:3, :3]).T}
    return {k: v.astype(np.float32) for k, v in out.items()}


def _quiet(color: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
    """The pixels with every NaN a quiet one.  An output the shader never writes is undefined, and may read
    back as a signalling NaN, which raises "invalid value" in every later float conversion (nondeterministically,
    as the driver's memory happens to be); the grader judges NaN by its NaN policy, whichever kind."""
    return np.where(np.isnan(color), np.float32(np.nan), color)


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
        # Per mesh: one buffer per attribute, the index buffer and the index count.
        self._meshes: dict[MeshSpec, tuple[dict[str, moderngl.Buffer], moderngl.Buffer, int]] = {}
        self._textures: dict[object, moderngl.Texture] = {}
        self._units: set[int] = set()  # texture units some draw bound a texture to

    def program(self, vertex: str, fragment: str) -> moderngl.Program:
        """Compile and link; raises moderngl.Error with the driver's log."""
        return self.ctx.program(vertex_shader=vertex, fragment_shader=fragment)

    def _mesh(self, spec: MeshSpec) -> tuple[dict[str, moderngl.Buffer], moderngl.Buffer, int]:
        if spec not in self._meshes:
            mesh = mesh_of(spec)
            buffers = {name: self.ctx.buffer(data.tobytes()) for name, data in mesh.attributes.items()}
            self._meshes[spec] = (buffers, self.ctx.buffer(mesh.indices.tobytes()), mesh.indices.size)
        return self._meshes[spec]

    def vertex_array(self, program: moderngl.Program, spec: MeshSpec,
                     inputs: Sequence[tuple[str, str, int]]) -> moderngl.VertexArray:
        """A vertex array feeding the mesh's attributes to the program's inputs, each given as (input name,
        attribute, components the shader reads); an attribute the mesh lacks is left out (GL then reads
        the input's constant default, (0, 0, 0, 1))."""
        buffers, ibo, _ = self._mesh(spec)
        content = []
        for name, attribute, components in inputs:
            if attribute not in buffers:
                continue
            stored = ATTRIBUTES[attribute]
            used = min(components, stored)
            fmt = f"{used}f" + (f" {stored - used}x4" if used < stored else "")
            content.append((buffers[attribute], fmt, name))
        return self.ctx.vertex_array(program, content, index_buffer=ibo, index_element_size=4)

    def bind_texture(self, unit: int, texture: Texture | None,
                     neutral: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)) -> None:
        """Bind an assignment's texture (or, for None, a one-texel texture of the ``neutral`` colour) to a
        texture unit; each is uploaded once per context."""
        key: object = (texture.id, str(texture.path)) if texture is not None else neutral
        if key not in self._textures:
            self._textures[key] = self._upload(texture) if texture is not None else self._constant(neutral)
        self._textures[key].use(location=unit)
        self._units.add(unit)

    def bind_textures(self, requests: Sequence[tuple[int, Texture | None, tuple[float, float, float, float]]]
                      ) -> None:
        """Bind each (unit, texture, neutral colour) and black to every other unit an earlier draw used: a
        sampler the grader does not set (unit 0 by default) reads black, never an earlier draw's texture."""
        for unit in sorted(self._units - {u for u, _, _ in requests}):
            self.bind_texture(unit, None)
        for unit, texture, neutral in requests:
            self.bind_texture(unit, texture, neutral)

    def _upload(self, texture: Texture) -> moderngl.Texture:
        with PILImage.open(texture.path) as image:
            # GL's first row is the bottom one: v = 0 at the bottom of the picture, as every tool has it.
            rgba = image.convert("RGBA").transpose(PILImage.Transpose.FLIP_TOP_BOTTOM)
        internal = _GL_SRGB8_ALPHA8 if texture.srgb else _GL_RGBA8
        made = self.ctx.texture(rgba.size, 4, rgba.tobytes(), internal_format=internal)
        made.repeat_x = made.repeat_y = texture.wrap == "repeat"
        linear = texture.filter == "linear"
        if texture.mipmaps:
            made.build_mipmaps()
            made.filter = (moderngl.LINEAR_MIPMAP_LINEAR if linear else moderngl.NEAREST_MIPMAP_NEAREST,
                           moderngl.LINEAR if linear else moderngl.NEAREST)
        else:
            made.filter = (moderngl.LINEAR, moderngl.LINEAR) if linear else (moderngl.NEAREST, moderngl.NEAREST)
        return made

    def _constant(self, colour: tuple[float, float, float, float]) -> moderngl.Texture:
        # Float texels: a neutral normal (0.5, 0.5, 1) is exact, which 8 bits (128/255) are not.
        made = self.ctx.texture((1, 1), 4, np.asarray(colour, dtype=np.float32).tobytes(), dtype="f4")
        made.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return made

    def begin(self, scene: Scene) -> None:
        """Clear to the scene's background and set SHADERed's render state: depth test, back-face culling."""
        self.fbo.use()
        self.ctx.viewport = (0, 0, self.size, self.size)
        self.ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.ctx.depth_func = "<"
        self.ctx.front_face = "ccw"
        self.ctx.cull_face = "back"
        self.fbo.clear(*scene.background, 1.0, depth=1.0)

    def draw_mesh(self, vao: moderngl.VertexArray, spec: MeshSpec) -> None:
        """Draw one object's triangles into the current frame."""
        vao.render(moderngl.TRIANGLES, vertices=self._mesh(spec)[2])

    def read(self, with_depth: bool = False) -> Frame:
        """Read back the frame drawn since ``begin``."""
        raw = self.fbo.read(components=3, dtype="f4")
        color = _quiet(np.frombuffer(raw, dtype=np.float32).reshape(self.size, self.size, 3)[::-1])
        depth = None
        if with_depth:
            d = self.fbo.read(attachment=-1, components=1, dtype="f4")
            depth = np.frombuffer(d, dtype=np.float32).reshape(self.size, self.size)[::-1]
        return Frame(np.ascontiguousarray(color), None if depth is None else np.ascontiguousarray(depth))
