// The live preview page (server/web/templates/preview.html): a CodeMirror editor in place of each textarea
// (the textarea stays in the form and always holds exactly the editor's text, so "Submit this" sends what
// the editor shows through the normal submit form), a WebGL2 canvas that draws the chosen check situation
// on every edit (debounced), the grader's reference image beside it with result.js's slider and flip, the
// signed diff, and compile errors shown inline on the student's own lines.

import { cpp } from "@codemirror/lang-cpp";
import { indentUnit } from "@codemirror/language";
import { lintGutter, setDiagnostics } from "@codemirror/lint";
import { EditorView, basicSetup } from "codemirror";

import { drawDiff, imagePixels, matchShare } from "./compare.js";
import { Preview } from "./gl.js";
import "./preview.css";

const DEBOUNCE_MS = 300;

// The editor lives in a shadow root: there CodeMirror's styles go into constructed style sheets, which the
// pages' Content Security Policy (no inline style) allows, where a <style> element would be refused.
// The lint package draws its underline and gutter marks as data: images, which the pages' policy (img-src
// 'self') refuses: they are drawn with text decoration, a background and a glyph instead.
const THEME = EditorView.theme({
  "&": { border: "1px solid #bbb", maxHeight: "32rem", fontSize: "14px", backgroundColor: "#fff" },
  ".cm-scroller": { overflow: "auto", fontFamily: "monospace" },
  ".cm-lintRange-error": { backgroundImage: "none", backgroundColor: "#ffd7d7",
    textDecoration: "underline wavy #b32400", textDecorationSkipInk: "none" },
  ".cm-lintRange-warning": { backgroundImage: "none", textDecoration: "underline wavy #8a4b00" },
  ".cm-lint-marker": { content: "none" },
  ".cm-lint-marker-error::before": { content: '"\u2716"', color: "#b32400", fontWeight: "bold" },
  ".cm-lint-marker-warning::before": { content: '"!"', color: "#8a4b00", fontWeight: "bold" },
});

function editorFor(textarea, onChange) {
  const label = document.querySelector(`label[for="${textarea.id}"]`);
  const host = document.createElement("div");
  host.className = "preview-editor";
  host.dataset.stage = textarea.dataset.stage;
  textarea.after(host);
  const shadow = host.attachShadow({ mode: "open" });
  const view = new EditorView({
    doc: textarea.value,
    parent: shadow,
    root: shadow,
    extensions: [basicSetup, cpp(), indentUnit.of("    "), lintGutter(), THEME,
      // (tabindex: the editable content is focusable anyway; said explicitly so checkers see the scroller's
      // content can take the keyboard)
      EditorView.contentAttributes.of({ "aria-label": label.textContent, tabindex: "0" }),
      EditorView.updateListener.of((update) => {
        if (update.docChanged) {
          textarea.value = update.state.doc.toString();
          onChange();
        }
      })],
  });
  textarea.hidden = true;
  label.addEventListener("click", () => view.focus());
  return view;
}

function showDiagnostics(view, messages) {
  const doc = view.state.doc;
  const diagnostics = messages.filter((m) => m.line !== null && m.line <= doc.lines).map((m) => {
    const line = doc.line(m.line);
    return { from: line.from, to: line.to, severity: m.error === false ? "warning" : "error", message: m.text };
  });
  view.dispatch(setDiagnostics(view.state, diagnostics));
}

function listItem(text, className) {
  const li = document.createElement("li");
  li.className = className;
  li.textContent = text;
  return li;
}

function situations(data, select) {
  const all = [];
  for (const task of data.tasks) {
    const group = document.createElement("optgroup");
    group.label = task.title;
    for (const check of task.checks) {
      const option = document.createElement("option");
      option.value = String(all.length);
      option.textContent = `${task.title}: ${check.name} (${check.scene})`;
      group.append(option);
      all.push({ task, check });
    }
    select.append(group);
  }
  return all;
}

async function start(root) {
  const status = document.getElementById("preview-status");
  const errors = document.getElementById("preview-errors");
  const data = await (await fetch(root.dataset.api, { credentials: "same-origin" })).json();
  const canvas = document.getElementById("preview-canvas");
  const preview = new Preview(canvas, data);
  if (!preview.available) {
    root.hidden = false;
    status.textContent = "This browser offers no WebGL2, so there is no live preview here; you can still submit below.";
    status.dataset.state = "unavailable";
    return;
  }
  const select = document.getElementById("situation");
  const all = situations(data, select);
  const reference = document.getElementById("reference-image");
  const diff = document.getElementById("diff-canvas");
  const editors = {};
  let timer = 0;
  let referencePixels = null;

  const compareNow = () => {
    if (!referencePixels) return;
    const mine = preview.pixels();
    drawDiff(diff, mine, referencePixels, data.size);
    const { within, pixels } = matchShare(mine, referencePixels, data.tolerance);
    const share = (100 * within) / pixels;
    status.dataset.within = share.toFixed(2);
    return share;
  };

  const redraw = () => {
    const { check } = all[Number(select.value)];
    const result = preview.use(editors.vertex.state.doc.toString(), editors.fragment.state.doc.toString());
    for (const stage of ["vertex", "fragment"]) {
      showDiagnostics(editors[stage], result.messages.filter((m) => m.stage === stage));
    }
    errors.replaceChildren(
      ...result.messages.map((m) => listItem(`${m.stage === "link" ? "linking" : `${m.stage} shader`}` +
        `${m.line ? `, line ${m.line}` : ""}: ${m.text}`, "preview-error")),
      ...result.unsupported.map((u) => listItem(`${u.stage} shader, line ${u.line}: ${u.what} cannot be previewed in ` +
        "the browser. You can still submit: the grader judges it.", "preview-unsupported")),
      ...result.notes.map((n) => listItem(n, "preview-note")));
    if (!result.ok) {
      delete root.dataset.drawn;
      status.dataset.state = "error";
      status.textContent = "Your shaders did not compile in the browser (see the marked lines); the canvas shows " +
        "the last version that did. The grader may still accept them: it compiles GLSL 3.30 itself.";
      return;
    }
    preview.draw(check);
    const share = compareNow();
    // The situation shown, once drawn beside its reference (what the tests and benchmarks wait for).
    if (share === undefined) delete root.dataset.drawn;
    else root.dataset.drawn = select.value;
    status.dataset.state = "drawn";
    status.textContent = share === undefined ? "Drawn." : `Drawn: ${share.toFixed(1)}% of the pixels are within the ` +
      `grader's tolerance (${data.tolerance}) of its reference image for this situation.`;
  };

  const schedule = () => {
    window.clearTimeout(timer);
    delete root.dataset.drawn;
    status.dataset.state = "pending";
    timer = window.setTimeout(redraw, DEBOUNCE_MS);
  };

  const choose = async () => {
    const { check } = all[Number(select.value)];
    referencePixels = null;
    delete root.dataset.drawn;
    reference.src = check.reference;
    redraw();
    const wanted = select.value;
    try {
      await reference.decode();
    } catch {
      if (select.value === wanted) status.textContent = "The grader's reference image could not be loaded.";
      return;
    }
    if (select.value !== wanted) return; // another situation was chosen meanwhile
    referencePixels = imagePixels(reference, data.size);
    redraw();
  };

  for (const textarea of document.querySelectorAll("#preview-form textarea[data-stage]")) {
    editors[textarea.dataset.stage] = editorFor(textarea, schedule);
  }
  select.addEventListener("change", choose);
  root.hidden = false;
  await choose();
}

const root = document.getElementById("preview");
if (root) {
  start(root).catch((error) => {
    const status = document.getElementById("preview-status");
    root.hidden = false;
    status.dataset.state = "failed";
    status.textContent = `The live preview failed to start (${error}); you can still submit below.`;
  });
}
