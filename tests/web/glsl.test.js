// web/preview/glsl.js under node's test runner (tests/web/test_glsl.py runs it with the suite).
import assert from "node:assert/strict";
import { test } from "node:test";

import { mapMessages, parseLog, translate } from "../../web/preview/glsl.js";

const at = (t, text) => t.lines[t.code.split("\n").indexOf(text)];

test("the ES version line and precision come first and every other line maps to the student's own", () => {
  const t = translate("// header\n#version 330 core\nin vec3 v;\nvoid main() {}\n", "fragment");
  const code = t.code.split("\n");
  assert.deepEqual(code.slice(0, 3), ["#version 300 es", "precision highp float;", "precision highp int;"]);
  assert.deepEqual(t.lines, [null, null, null, 1, 2, 3, 4, 5]);
  assert.equal(at(t, "in vec3 v;"), 3);
  assert.equal(code[t.lines.indexOf(2)], "");  // the student's own version line is left empty
});

test("a source without a version line is GLSL 3.30 all the same", () => {
  const t = translate("void main() {}", "vertex");
  assert.equal(t.code, "#version 300 es\nprecision highp float;\nprecision highp int;\nvoid main() {}");
});

test("a compile error maps back to the student's line, and one on an added line to none", () => {
  const t = translate("#version 330 core\nvoid main() {\n  float x = ;\n}\n", "fragment");
  const log = "ERROR: 0:6: '' : syntax error\nERROR: 0:2: 'p' : on an added line\n";
  const mapped = mapMessages(parseLog(log), t.lines);
  assert.deepEqual(mapped.map((m) => m.line), [3, null]);
  assert.equal(mapped[0].text, "'' : syntax error");
});

test("layout(location) stays on vertex inputs and goes where ES forbids it", () => {
  const v = translate("layout(location = 0) in vec3 pos;\nlayout(location = 1) out vec3 n;\n", "vertex");
  assert.match(v.code, /layout\(location = 0\) in vec3 pos;/);
  assert.match(v.code, /\nout vec3 n;/);
  const f = translate("layout(location=0) in vec3 n;\nlayout(location = 0) out vec4 c;\nlayout(location = 3) uniform float s;\n", "fragment");
  assert.match(f.code, /\nin vec3 n;\nlayout\(location = 0\) out vec4 c;\nuniform float s;/);
  assert.deepEqual(f.located, [{ line: 1, location: 0, name: "n" }]);
});

test("a uniform's initialiser is dropped (the grader sets the uniform)", () => {
  assert.match(translate("uniform float shininess = 32.0; // alpha\n", "fragment").code, /\nuniform float shininess; \/\/ alpha\n/);
});

test("only on retry: integer constants become floats where GLSL 3.30 converts them, integers stay", () => {
  const source = "void main() {\n  float d = max(dot(n, l), 0);\n  for (int i = 0; i < 4; i++) {}\n  x = a[2] * 2;\n" +
    "  const vec3 h = normalize(l + v);\n  int k = 3 << 1;\n}\n";
  assert.match(translate(source, "fragment").code, /max\(dot\(n, l\), 0\);/);
  const relaxed = translate(source, "fragment", { relaxed: true }).code;
  assert.match(relaxed, /max\(dot\(n, l\), 0\.0\);/);
  assert.match(relaxed, /for \(int i = 0; i < 4; i\+\+\)/);
  assert.match(relaxed, /x = a\[2\] \* 2\.0;/);
  assert.match(relaxed, /\n {2}vec3 h = normalize\(l \+ v\);/);
  assert.match(relaxed, /int k = 3 << 1;/);
});

test("in/out interface blocks become plain variables paired by block name", () => {
  const v = translate("out VS_OUT {\n    vec3 FragPos;\n    flat vec3 Normal;\n} vs_out;\nvoid main() { vs_out.FragPos = p; }\n", "vertex");
  const code = v.code.split("\n");
  assert.deepEqual(code.slice(3, 7), ["", "out vec3 VS_OUT_FragPos;", "flat out vec3 VS_OUT_Normal;", ""]);
  assert.equal(code[7], "void main() { VS_OUT_FragPos = p; }");
  const f = translate("in VS_OUT { vec3 FragPos; vec3 Normal; } fs_in;\nvoid main() { c = fs_in . Normal; }\n", "fragment");
  assert.match(f.code, /\nin vec3 VS_OUT_FragPos; in vec3 VS_OUT_Normal;\nvoid main\(\) \{ c = VS_OUT_Normal; \}/);
  assert.deepEqual(f.notes, ["`in`/`out` interface blocks were drawn as plain variables"]);
});

test("what ES lacks is named with its line, comments aside", () => {
  const t = translate("#version 330 core\n// noperspective in a comment\nnoperspective in vec3 n;\nuniform sampler1D ramp;\n", "fragment");
  assert.deepEqual(t.unsupported.map((u) => [u.line, u.what]),
    [[3, "`noperspective` interpolation"], [4, "1D, rectangle and buffer textures"]]);
});

test("located varyings are listed, and a rename takes whole words only", () => {
  const f = translate("layout(location = 1) in vec3 worldPos;\nvoid main() { c = worldPos + worldPosition; }\n",
    "fragment", { rename: { worldPos: "v_position" } });
  assert.deepEqual(f.located, [{ line: 1, location: 1, name: "v_position" }]);
  assert.match(f.code, /\nin vec3 v_position;\nvoid main\(\) \{ c = v_position \+ worldPosition; \}/);
});
