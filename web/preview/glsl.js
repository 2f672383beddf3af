// GLSL 3.30 core -> GLSL ES 3.00 for WebGL2, line by line, keeping a map from each line of the translated
// source back to the student's own line (null for the lines the translation adds), so that the browser's
// compile errors point at the student's line.  Constructs ES 3.00 lacks are reported, not guessed at.

// What ES 3.00 has no counterpart for (the preview says so; the grader still grades them).
const UNSUPPORTED = [
  [/\bnoperspective\b/, "`noperspective` interpolation"],
  [/\bsampler(1D|2DRect|Buffer|1DArray)\w*\b/, "1D, rectangle and buffer textures"],
  [/\bgl_ClipDistance\b/, "`gl_ClipDistance`"],
  [/\bgl_PrimitiveID\b/, "`gl_PrimitiveID`"],
  [/\b(d(vec[234]|mat[234](x[234])?)|double)\b/, "double precision"],
  [/^\s*#\s*extension\b/, "`#extension` directives"],
];

const VERSION = /^\s*#\s*version\b.*$/;

function stripComments(line, state) {
  // Only to look at tokens: block comments may span lines (state.block carries that over).
  let out = "";
  let i = 0;
  while (i < line.length) {
    if (state.block) {
      const end = line.indexOf("*/", i);
      if (end < 0) return out;
      state.block = false;
      i = end + 2;
    } else if (line.startsWith("//", i)) {
      return out;
    } else if (line.startsWith("/*", i)) {
      state.block = true;
      i += 2;
    } else {
      out += line[i];
      i += 1;
    }
  }
  return out;
}

// Drop `layout(location = N)` where ES 3.00 forbids it: vertex outputs, fragment inputs, uniforms (GLSL 4.3).
function dropLayout(line, stage) {
  const qualifier = stage === "vertex" ? "(?:out|uniform)" : "(?:in|uniform)";
  const pattern = new RegExp(`\\blayout\\s*\\(\\s*location\\s*=\\s*\\d+\\s*\\)\\s*(?=(?:(?:flat|smooth|centroid)\\s+)*${qualifier}\\b)`);
  return line.replace(pattern, "");
}

// `uniform T name = value;` (GLSL 1.20+) is not ES: the grader sets every uniform it knows anyway.
function dropUniformInitialiser(line) {
  return line.replace(/^(\s*uniform\s+(?:(?:lowp|mediump|highp)\s+)?\w+\s+\w+)\s*=[^;]*;/, "$1;");
}

// The source with its comments blanked out (newlines and every offset kept), to search for code alone.
function blankComments(text) {
  return text.replace(/\/\*[\s\S]*?\*\/|\/\/[^\n]*/g, (comment) => comment.replace(/[^\n]/g, " "));
}

const BLOCK = /(?:\blayout\s*\([^)]*\)\s*)?((?:\b(?:flat|smooth|centroid)\s+)*)\b(in|out)\s+(\w+)\s*\{([^}]*)\}\s*(\w*)\s*;/g;
const MEMBER = /((?:\b(?:flat|smooth|centroid)\s+)*)(?:\b(?:lowp|mediump|highp)\s+)?\b(\w+)\s+(\w+)\s*(\[\s*\d+\s*\])?\s*;/g;

// ES 3.00 has no `in`/`out` interface blocks: each member becomes a plain variable on its own line, named
// `Block_member` (blocks pair across stages by block name), and `instance.member` is renamed to match.
// Returns {replaced: Map(line index -> text), renames: [[RegExp, replacement]]}.
function flattenBlocks(source) {
  const code = blankComments(source);
  const lineOf = (offset) => code.slice(0, offset).split("\n").length - 1;
  const replaced = new Map();
  const renames = [];
  for (const block of code.matchAll(BLOCK)) {
    const [whole, interpolation, storage, name, members, instance] = block;
    const first = lineOf(block.index);
    const last = lineOf(block.index + whole.length);
    for (let line = first; line <= last; line++) replaced.set(line, "");
    const start = block.index + whole.indexOf("{") + 1;
    for (const member of members.matchAll(MEMBER)) {
      const [, own, type, field, array] = member;
      const line = lineOf(start + member.index);
      const declared = `${own || interpolation}${storage} ${type} ${instance ? `${name}_${field}` : field}${array || ""};`;
      replaced.set(line, `${replaced.get(line)} ${declared}`.trim());
    }
    if (instance) renames.push([new RegExp(`\\b${instance}\\s*\\.\\s*(\\w+)`, "g"), `${name}_$1`]);
  }
  return { replaced, renames };
}

/**
 * Translate one stage.  Returns {code, lines, notes, unsupported, located}: `lines[i]` is the student's line
 * number (1-based) of translated line i+1, or null; `notes` say what was changed; `unsupported` lists
 * constructs the preview cannot draw, each {line, what}; `located` the varyings declared with a location,
 * each {line, location, name} (ES pairs varyings by name: `options.rename`, {old: new}, renames words).
 */
export function translate(source, stage, options = {}) {
  const input = source.replace(/\r\n?/g, "\n").split("\n");
  const out = [];
  const lines = [];
  const notes = [];
  const unsupported = [];
  const located = []; // varyings with a location, which ES pairs by name instead
  const state = { block: false };
  const blocks = flattenBlocks(input.join("\n"));
  if (blocks.replaced.size) notes.push("`in`/`out` interface blocks were drawn as plain variables");
  let versionAt = -1;
  let depth = 0; // braces open before this line: inside a function body (or a struct) when above 0
  for (let i = 0; i < input.length; i++) {
    const code = stripComments(input[i], { ...state });
    stripComments(input[i], state);
    if (versionAt < 0 && VERSION.test(code)) {
      versionAt = i; // ES wants its version line first of all: it is added above, this one left empty
      const version = code.match(/#\s*version\s+(\d+)/);
      if (version && Number(version[1]) > 330) {
        notes.push(`#version ${version[1]} is previewed as GLSL ES 3.00`);
      }
      out.push("");
      lines.push(i + 1);
      continue;
    }
    for (const [pattern, what] of UNSUPPORTED) {
      if (pattern.test(code)) unsupported.push({ line: i + 1, what });
    }
    let own = blocks.replaced.has(i) ? blocks.replaced.get(i) : input[i];
    for (const [pattern, name] of blocks.renames) own = own.replace(pattern, name);
    for (const [from, to] of Object.entries(options.rename || {})) own = own.replace(new RegExp(`\\b${from}\\b`, "g"), to);
    const unlaid = dropLayout(own, stage);
    if (unlaid !== own && !/\buniform\b/.test(code)) {
      const m = own.match(/location\s*=\s*(\d+)\s*\)\s*(?:(?:flat|smooth|centroid)\s+)*(?:in|out)\s+\w+\s+(\w+)/);
      located.push({ line: i + 1, location: m ? Number(m[1]) : null, name: m ? m[2] : null });
    }
    let text = dropUniformInitialiser(unlaid);
    if (options.relaxed && !/^\s*#/.test(code)) {
      text = floatLiterals(text);
      // GLSL 4.20 allows a `const` local with a non-constant initialiser; ES does not: a plain local then.
      if (depth > 0) text = text.replace(/\bconst\s+(?!in\b)/g, "");
    }
    for (const c of code) depth += c === "{" ? 1 : c === "}" ? -1 : 0;
    out.push(text);
    lines.push(i + 1);
  }
  out.unshift("#version 300 es", "precision highp float;", "precision highp int;");
  lines.unshift(null, null, null);
  return { code: out.join("\n"), lines, notes, unsupported, located };
}

// GLSL 3.30 converts int to float implicitly (`max(x, 0)`, `pow(s, 32)`, `vec3 c = 2 * v`); ES 3.00 does not.
// Tried only when the source as written does not compile: an integer literal becomes a float literal
// unless it is an array size or index, a layout value, a bit shift or mask, or part of an integer
// declaration (`int i = 0`, a loop counter).
function floatLiterals(line) {
  if (/\b(int|uint|ivec[234]|uvec[234]|bool)\s+\w+\s*(=|;|\[)/.test(line) || /\blayout\s*\(/.test(line)) return line;
  let depth = 0;
  let out = "";
  const token = /(\d+\.\d*(?:[eE][+-]?\d+)?[fF]?|\.\d+(?:[eE][+-]?\d+)?[fF]?|\d+[eE][+-]?\d+[fF]?|0[xX][0-9a-fA-F]+[uU]?|\d+[uU]?|[A-Za-z_]\w*|\[|\]|<<|>>|[&|^%]|.)/g;
  let match;
  let previous = "";
  while ((match = token.exec(line)) !== null) {
    const t = match[0];
    if (t === "[") depth += 1;
    if (t === "]") depth = Math.max(0, depth - 1);
    const integer = /^\d+$/.test(t);
    out += integer && depth === 0 && !["<<", ">>", "&", "|", "^", "%"].includes(previous) ? `${t}.0` : t;
    if (t.trim()) previous = t;
  }
  return out;
}

/** The browser's compile log as [{line, text}] in the translated source's numbering (ANGLE: `ERROR: 0:12: ...`). */
export function parseLog(log) {
  const out = [];
  for (const raw of (log || "").split("\n")) {
    const m = raw.match(/^(?:ERROR|WARNING):\s*\d+:(\d+):\s*(.*)$/);
    if (m) out.push({ line: Number(m[1]), text: m[2].trim(), error: raw.startsWith("ERROR") });
    else if (raw.trim()) out.push({ line: null, text: raw.trim(), error: true });
  }
  return out;
}

/** Compile messages mapped back to the student's own lines (a message on an added line keeps no line). */
export function mapMessages(messages, lines) {
  return messages.map((m) => ({ ...m, line: m.line !== null && m.line >= 1 ? lines[m.line - 1] ?? null : null }));
}
