// Drawing a check situation with the student's program in WebGL2, with the grader's render state
// (grader/render.py, SHADERed's): depth test LESS, back faces culled, counter-clockwise fronts, no blending,
// cleared to the scene's background, at the grader's image size, without antialiasing.

import { NameTable } from "./binding.js";
import { mapMessages, parseLog, translate } from "./glsl.js";

const SETTERS = {
  float: (gl, at, v) => gl.uniform1fv(at, v.slice(0, 1)),
  vec2: (gl, at, v) => gl.uniform2fv(at, v.slice(0, 2)),
  vec3: (gl, at, v) => gl.uniform3fv(at, v.slice(0, 3)),
  vec4: (gl, at, v) => gl.uniform4fv(at, v.slice(0, 4)),
  mat4: (gl, at, v) => gl.uniformMatrix4fv(at, false, v),
  mat3: (gl, at, v) => gl.uniformMatrix3fv(at, false, [v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10]]),
};

function typeName(gl, type) {
  return { [gl.FLOAT]: "float", [gl.FLOAT_VEC2]: "vec2", [gl.FLOAT_VEC3]: "vec3", [gl.FLOAT_VEC4]: "vec4",
    [gl.FLOAT_MAT3]: "mat3", [gl.FLOAT_MAT4]: "mat4" }[type] || null;
}

function decode(base64, Kind) {
  const bytes = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
  return new Kind(bytes.buffer);
}

export class Preview {
  constructor(canvas, data) {
    this.data = data;
    this.gl = canvas.getContext("webgl2", { antialias: false, preserveDrawingBuffer: true, premultipliedAlpha: false, alpha: false });
    this.uniformNames = new NameTable(data.quantities);
    this.inputNames = new NameTable(data.inputs);
    this.quantities = new Map(data.quantities.map((q) => [q.id, q]));
    this.meshes = new Map();
    this.program = null;
  }

  get available() {
    return this.gl !== null;
  }

  _mesh(name) {
    if (!this.meshes.has(name)) {
      const gl = this.gl;
      const mesh = this.data.scenes[name].mesh;
      const buffers = {};
      for (const [id, attribute] of Object.entries(mesh.attributes)) {
        const buffer = gl.createBuffer();
        gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
        gl.bufferData(gl.ARRAY_BUFFER, decode(attribute.data, Float32Array), gl.STATIC_DRAW);
        buffers[id] = { buffer, components: attribute.components };
      }
      const indices = gl.createBuffer();
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, indices);
      gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, decode(mesh.indices, Uint32Array), gl.STATIC_DRAW);
      this.meshes.set(name, { buffers, indices, count: mesh.count });
    }
    return this.meshes.get(name);
  }

  _compile(type, translated, stage) {
    const gl = this.gl;
    const shader = gl.createShader(type);
    gl.shaderSource(shader, translated.code);
    gl.compileShader(shader);
    const ok = gl.getShaderParameter(shader, gl.COMPILE_STATUS);
    const messages = ok ? [] : mapMessages(parseLog(gl.getShaderInfoLog(shader)), translated.lines)
      .map((m) => ({ ...m, stage }));
    return { shader, ok, messages };
  }

  // Both stages as written (translated), then, for a stage that fails, once more with integer literals
  // made floats (GLSL 3.30's implicit conversion); the errors shown are those of the source as written.
  _stage(type, source, stage, rename = {}) {
    const plain = translate(source, stage, { rename });
    const first = this._compile(type, plain, stage);
    if (first.ok) return { ...first, translated: plain, converted: false };
    const floats = translate(source, stage, { relaxed: true, rename });
    const second = this._compile(type, floats, stage);
    if (second.ok) {
      this.gl.deleteShader(first.shader);
      return { ...second, translated: floats, converted: true };
    }
    this.gl.deleteShader(second.shader);
    return { ...first, translated: plain, converted: false };
  }

  /** Compile and link; returns {ok, messages, notes, unsupported}, keeping the last program that linked.
   * GLSL 4.10 may pair varyings by `layout(location)` under different names, ES pairs them by name: when
   * the program does not link as written, the fragment's located inputs take the vertex outputs' names. */
  use(vertexSource, fragmentSource) {
    const first = this._use(vertexSource, fragmentSource, {});
    if (first.ok || !first.pairs) return first;
    const rename = {};
    for (const input of first.pairs.fragment) {
      const output = first.pairs.vertex.find((o) => o.location === input.location);
      if (output && output.name && input.name && output.name !== input.name) rename[input.name] = output.name;
    }
    if (!Object.keys(rename).length) return first;
    const second = this._use(vertexSource, fragmentSource, rename);
    if (!second.ok) return first;
    second.notes.push("varyings paired by `layout(location)` under different names were drawn paired by name");
    return second;
  }

  _use(vertexSource, fragmentSource, rename) {
    const gl = this.gl;
    const vs = this._stage(gl.VERTEX_SHADER, vertexSource, "vertex");
    const fs = this._stage(gl.FRAGMENT_SHADER, fragmentSource, "fragment", rename);
    const notes = [...vs.translated.notes.map((n) => `vertex shader: ${n}`), ...fs.translated.notes.map((n) => `fragment shader: ${n}`)];
    for (const [st, name] of [[vs, "vertex"], [fs, "fragment"]]) {
      if (st.converted) notes.push(`${name} shader: integer constants were drawn as floats (GLSL 3.30 converts them) and local ` +
        "`const`s with computed values as plain variables (GLSL 4.20 allows them)");
    }
    const unsupported = [...vs.translated.unsupported.map((u) => ({ ...u, stage: "vertex" })),
      ...fs.translated.unsupported.map((u) => ({ ...u, stage: "fragment" }))];
    const result = { ok: false, messages: [...vs.messages, ...fs.messages], notes, unsupported };
    if (vs.ok && fs.ok) {
      const program = gl.createProgram();
      gl.attachShader(program, vs.shader);
      gl.attachShader(program, fs.shader);
      gl.linkProgram(program);
      if (gl.getProgramParameter(program, gl.LINK_STATUS)) {
        if (this.program) gl.deleteProgram(this.program.handle);
        this.program = this._introspect(program);
        result.ok = true;
      } else {
        result.messages.push({ stage: "link", line: null, error: true, text: (gl.getProgramInfoLog(program) || "the program did not link").trim() });
        if (vs.translated.located.length && fs.translated.located.length) {
          result.pairs = { vertex: vs.translated.located, fragment: fs.translated.located };
          unsupported.push({ stage: "fragment", line: fs.translated.located[0].line,
            what: "varyings paired by `layout(location)` under different names" });
        }
        gl.deleteProgram(program);
      }
    }
    gl.deleteShader(vs.shader);
    gl.deleteShader(fs.shader);
    return result;
  }

  _introspect(handle) {
    const gl = this.gl;
    const uniforms = [];
    for (let i = 0; i < gl.getProgramParameter(handle, gl.ACTIVE_UNIFORMS); i++) {
      const info = gl.getActiveUniform(handle, i);
      const quantity = this.uniformNames.resolve(info.name);
      const type = typeName(gl, info.type);
      if (quantity && type) uniforms.push({ at: gl.getUniformLocation(handle, info.name), quantity, type });
    }
    const attributes = [];
    for (let i = 0; i < gl.getProgramParameter(handle, gl.ACTIVE_ATTRIBUTES); i++) {
      const info = gl.getActiveAttrib(handle, i);
      if (info.name.startsWith("gl_")) continue;
      const location = gl.getAttribLocation(handle, info.name);
      const input = this.inputNames.resolve(info.name) ??
        (this.data.inputs.find((v) => v.location === location) || {}).id;
      if (input) attributes.push({ location, input, components: typeName(gl, info.type) === "vec4" ? 4 : 3 });
    }
    return { handle, uniforms, attributes, arrays: new Map() };
  }

  _vertexArray(sceneName) {
    const gl = this.gl;
    const program = this.program;
    if (!program.arrays.has(sceneName)) {
      const mesh = this._mesh(sceneName);
      const vao = gl.createVertexArray();
      gl.bindVertexArray(vao);
      for (const a of program.attributes) {
        const source = mesh.buffers[a.input];
        if (!source) continue;
        gl.bindBuffer(gl.ARRAY_BUFFER, source.buffer);
        gl.enableVertexAttribArray(a.location);
        gl.vertexAttribPointer(a.location, source.components, gl.FLOAT, false, 0, 0);
      }
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, mesh.indices);
      gl.bindVertexArray(null);
      program.arrays.set(sceneName, vao);
    }
    return program.arrays.get(sceneName);
  }

  /** Draw one check situation with the current program (nothing to draw without one). */
  draw(check) {
    const gl = this.gl;
    if (!this.program) return false;
    const scene = this.data.scenes[check.scene];
    gl.viewport(0, 0, this.data.size, this.data.size);
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LESS);
    gl.enable(gl.CULL_FACE);
    gl.cullFace(gl.BACK);
    gl.frontFace(gl.CCW);
    gl.disable(gl.BLEND);
    gl.clearColor(...scene.background, 1);
    gl.clearDepth(1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.useProgram(this.program.handle);
    for (const u of this.program.uniforms) {
      let value = check.uniforms[u.quantity];
      const q = this.quantities.get(u.quantity);
      if (u.type === "vec4" && value.length === 3) {
        value = [...value, ["position", "color", "camera"].includes(q.role) ? 1 : 0];
      }
      SETTERS[u.type](gl, u.at, value);
    }
    gl.bindVertexArray(this._vertexArray(check.scene));
    gl.drawElements(gl.TRIANGLES, this._mesh(check.scene).count, gl.UNSIGNED_INT, 0);
    gl.bindVertexArray(null);
    return true;
  }

  /** The canvas's pixels as RGBA bytes, top row first (as the reference image). */
  pixels() {
    const gl = this.gl;
    const size = this.data.size;
    const raw = new Uint8Array(size * size * 4);
    gl.readPixels(0, 0, size, size, gl.RGBA, gl.UNSIGNED_BYTE, raw);
    const out = new Uint8Array(raw.length);
    const row = size * 4;
    for (let y = 0; y < size; y++) out.set(raw.subarray((size - 1 - y) * row, (size - y) * row), y * row);
    return out;
  }
}
