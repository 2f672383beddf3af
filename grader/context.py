"""The one place where OpenGL contexts are created.

Backends: ``egl`` (Mesa's llvmpipe through EGL with no display, the default), ``osmesa`` (libOSMesa
made current through ctypes and handed to moderngl as a loader) and ``gpu`` (a hardware EGL device).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
from dataclasses import dataclass
from typing import Any

import moderngl

from grader.errors import RendererUnavailable

BACKENDS = ("egl", "osmesa", "gpu")
BACKEND_ENV = "SHADERGRADE_RENDERER"
DEVICE_ENV = "SHADERGRADE_EGL_DEVICE"

# OSMesa attribute tokens (GL/osmesa.h).
_OSMESA_FORMAT = 0x22
_OSMESA_DEPTH_BITS = 0x30
_OSMESA_STENCIL_BITS = 0x31
_OSMESA_PROFILE = 0x33
_OSMESA_CORE_PROFILE = 0x34
_OSMESA_CONTEXT_MAJOR_VERSION = 0x36
_OSMESA_CONTEXT_MINOR_VERSION = 0x37
_GL_RGBA = 0x1908
_GL_UNSIGNED_BYTE = 0x1401


@dataclass(frozen=True)
class RendererInfo:
    """What drew the images: recorded with every result."""

    backend: str
    renderer: str
    version: str

    def describe(self) -> str:
        """One line such as ``llvmpipe (LLVM 15.0.6, 256 bits); 4.5 (Core Profile) Mesa 22.3.6 [egl]``."""
        return f"{self.renderer}; {self.version} [{self.backend}]"


class GLContext:
    """A moderngl context plus whatever keeps its backend alive."""

    def __init__(self, ctx: moderngl.Context, backend: str, keepalive: Any = None) -> None:
        self.ctx = ctx
        self._keepalive = keepalive
        self.info = RendererInfo(backend, str(ctx.info["GL_RENDERER"]), str(ctx.info["GL_VERSION"]))

    def make_current(self) -> None:
        """Make this the thread's current context: a standalone context is current from its creation only
        until another is created in the process (a second assignment's grader), and GL calls made then go
        to that one (GL_INVALID_OPERATION on this one's objects).  Never "exited": the context stays
        current until another is made current."""
        if not isinstance(self._keepalive, _OSMesa):
            self.ctx.__enter__()  # type: ignore[no-untyped-call]  # moderngl types no __enter__

    def release(self) -> None:
        """Free the context (and, for OSMesa, the native context)."""
        self.ctx.release()
        if isinstance(self._keepalive, _OSMesa):
            self._keepalive.destroy()


def osmesa_library() -> str | None:
    """Path or soname of libOSMesa when this machine has it, else None."""
    for name in ("libOSMesa.so.8", "libOSMesa.so.6", ctypes.util.find_library("OSMesa")):
        if not name:
            continue
        try:
            ctypes.CDLL(name)
        except OSError:
            continue
        return name
    return None


def resolve_backend(backend: str | None) -> str:
    """The backend to use: the argument, else ``$SHADERGRADE_RENDERER``, else ``egl``."""
    chosen = backend or os.environ.get(BACKEND_ENV) or "egl"
    if chosen not in BACKENDS:
        raise RendererUnavailable(f"unknown renderer {chosen!r}; choose one of {', '.join(BACKENDS)}")
    return chosen


def create_context(backend: str | None = None, threads: int = 1) -> GLContext:
    """Create a headless OpenGL 3.3 core context.

    Args:
        backend: ``egl``, ``osmesa`` or ``gpu``; None reads ``$SHADERGRADE_RENDERER``.
        threads: llvmpipe's rasteriser thread count (pinned so results and costs are repeatable).

    Returns:
        The context, with its GL_RENDERER and GL_VERSION in ``info``.
    """
    chosen = resolve_backend(backend)
    # llvmpipe reads its thread count when the screen is created, so it must be set before.
    os.environ["LP_NUM_THREADS"] = str(threads)
    # Favour compile speed over code speed: every student program is new, so the JIT of its first draw
    # costs more than the few dozen small draws after it.  Without LLVM's optimisation passes and
    # with 128-bit vectors the example submission grades in about 0.29 s instead of 0.44 s
    # (benchmarks/floor.py).  Both knobs are Mesa's own; set them in the environment to override.
    os.environ.setdefault("GALLIVM_PERF", "nopt")
    os.environ.setdefault("LP_NATIVE_VECTOR_WIDTH", "128")
    if chosen == "osmesa":
        return _create_osmesa()
    if chosen == "egl":
        os.environ["LIBGL_ALWAYS_SOFTWARE"] = "1"
    else:
        os.environ.pop("LIBGL_ALWAYS_SOFTWARE", None)
        os.environ["GLCONTEXT_DEVICE_INDEX"] = os.environ.get(DEVICE_ENV, "0")
    try:
        ctx = moderngl.create_context(standalone=True, backend="egl", require=330)  # type: ignore[arg-type]
    except Exception as exc:  # glcontext raises bare Exception subclasses of several kinds
        raise RendererUnavailable(f"cannot create an EGL context ({chosen}): {exc}") from exc
    made = GLContext(ctx, chosen)
    if chosen == "gpu" and "llvmpipe" in made.info.renderer.lower():
        made.release()
        raise RendererUnavailable("no hardware EGL device: only Mesa's software renderer answered")
    return made


class _OSMesa:
    """A native OSMesa context made current on a tiny buffer (rendering goes to our own framebuffers)."""

    def __init__(self, soname: str) -> None:
        lib = ctypes.CDLL(soname)
        lib.OSMesaCreateContextAttribs.restype = ctypes.c_void_p
        lib.OSMesaCreateContextAttribs.argtypes = [ctypes.POINTER(ctypes.c_int), ctypes.c_void_p]
        lib.OSMesaMakeCurrent.restype = ctypes.c_ubyte
        lib.OSMesaMakeCurrent.argtypes = [
            ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_int,
        ]
        lib.OSMesaGetProcAddress.restype = ctypes.c_void_p
        lib.OSMesaGetProcAddress.argtypes = [ctypes.c_char_p]
        lib.OSMesaDestroyContext.argtypes = [ctypes.c_void_p]
        attrs = [
            _OSMESA_FORMAT, _GL_RGBA, _OSMESA_DEPTH_BITS, 24, _OSMESA_STENCIL_BITS, 0,
            _OSMESA_PROFILE, _OSMESA_CORE_PROFILE,
            _OSMESA_CONTEXT_MAJOR_VERSION, 3, _OSMESA_CONTEXT_MINOR_VERSION, 3, 0,
        ]
        self.lib = lib
        self.handle = lib.OSMesaCreateContextAttribs((ctypes.c_int * len(attrs))(*attrs), None)
        if not self.handle:
            raise RendererUnavailable("OSMesaCreateContextAttribs failed (no OpenGL 3.3 core profile)")
        self.buffer = (ctypes.c_ubyte * 64)()  # 4×4 RGBA: never drawn to
        if not lib.OSMesaMakeCurrent(self.handle, self.buffer, _GL_UNSIGNED_BYTE, 4, 4):
            raise RendererUnavailable("OSMesaMakeCurrent failed")

    def load_opengl_function(self, name: str) -> int:
        """moderngl's loader protocol: the address of a GL entry point."""
        return int(self.lib.OSMesaGetProcAddress(name.encode()) or 0)

    def release(self) -> None:
        """moderngl's loader protocol; the native context is destroyed by ``destroy``."""

    def destroy(self) -> None:
        """Destroy the native context."""
        if self.handle:
            self.lib.OSMesaDestroyContext(self.handle)
            self.handle = None


def _create_osmesa() -> GLContext:
    soname = osmesa_library()
    if soname is None:
        raise RendererUnavailable("libOSMesa is not installed (it was removed from Mesa 25.1 on)")
    native = _OSMesa(soname)
    moderngl.init_context(loader=native)
    return GLContext(moderngl.get_context(), "osmesa", native)
