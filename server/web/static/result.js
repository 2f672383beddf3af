// The result page: compare controls (slider and flip), and, while the submission waits or is graded, a
// light poll of its status that updates the page in place: the status line is a live region, the tab
// title changes when grading is done, and focus is never moved.  Without JavaScript a refresh link stays.
"use strict";

function compareControls(root) {
  for (const box of root.querySelectorAll("[data-compare-box]")) {
    const top = box.querySelector(".compare-top");
    const slider = box.querySelector("[data-slider]");
    const flip = box.querySelector("[data-flip]");
    const flipText = flip.querySelector("[data-flip-text]");
    const show = (percent) => { top.style.clipPath = `inset(0 ${100 - percent}% 0 0)`; };
    slider.addEventListener("input", () => show(Number(slider.value)));
    flip.addEventListener("click", () => {
      const reference = flip.getAttribute("aria-pressed") !== "true";
      flip.setAttribute("aria-pressed", String(reference));
      flipText.textContent = reference ? "Flip to yours" : "Flip to the reference";
      slider.value = reference ? 0 : 100;
      show(Number(slider.value));
    });
    show(Number(slider.value));
    box.hidden = false;
  }
}

const PENDING = ["queued", "running"];

// The submission's place in its student's line, worded as the server words it (result.html).
function placeInLine(position) {
  if (!position) return "";
  if (position === 1) return " (next in line)";
  const ahead = position - 1;
  return ` (number ${position} in line: ${ahead} submission${ahead > 1 ? "s" : ""} will be graded before it; ` +
    "students take turns, one submission each)";
}

function lineSpan(position) {
  if (!position) return [];
  const span = document.createElement("span");
  span.id = "queue-position";
  span.dataset.position = String(position);
  span.textContent = placeInLine(position).trim();
  return [" ", span];
}
const POLL_MS = 1000;

function follow(body) {
  const status = document.getElementById("status");
  const detail = document.getElementById("status-detail");
  const refresh = document.getElementById("refresh");
  const tick = async () => {
    let answer;
    try {
      answer = await fetch(body.dataset.api, { credentials: "same-origin", cache: "no-store" });
    } catch {
      window.setTimeout(tick, POLL_MS * 3); // the service may be restarting: try again, slower
      return;
    }
    if (!answer.ok) {
      window.setTimeout(tick, POLL_MS * 3);
      return;
    }
    const sub = await answer.json();
    if (PENDING.includes(sub.status)) {
      if (status.dataset.status !== sub.status) {
        status.textContent = sub.status;
        status.dataset.status = sub.status;
      }
      const wait = ": the result appears here when the grading is done.";
      if (detail.textContent !== placeInLine(sub.queue_position) + wait) {
        detail.replaceChildren(...lineSpan(sub.queue_position), wait);
      }
      window.setTimeout(tick, POLL_MS);
      return;
    }
    // Done: take the finished page's body and status line, and swap them in without a reload.
    const page = new DOMParser().parseFromString(await (await fetch(window.location.href,
      { credentials: "same-origin", cache: "no-store" })).text(), "text/html");
    const fresh = page.getElementById("result-body");
    if (fresh) {
      body.replaceChildren(...fresh.childNodes);
      body.removeAttribute("data-pending");
      window.shadergrade.localTimes(body);
      window.shadergrade.scrollStops(body);
      compareControls(body);
    }
    const freshDetail = page.getElementById("status-detail");
    detail.textContent = freshDetail ? freshDetail.textContent : "";
    status.textContent = sub.status;
    status.dataset.status = sub.status;
    refresh.hidden = true;
    document.title = page.title || document.title;
  };
  window.setTimeout(tick, POLL_MS);
}

compareControls(document);
const resultBody = document.getElementById("result-body");
if (resultBody && resultBody.hasAttribute("data-pending")) follow(resultBody);
