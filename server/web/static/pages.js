// What every page does with JavaScript (the CSP allows no inline script): times in the reader's zone, the
// submit form sent without leaving the page (so chosen files stay chosen), confirmations and copy buttons.
// Without JavaScript each page still works: times stay in UTC and forms post as usual.
"use strict";

const shadergrade = {
  // A <time data-local> written by the server in UTC, shown in the reader's zone (UTC stays on hover).
  localTimes(root) {
    for (const el of root.querySelectorAll("time[data-local]")) {
      const moment = new Date(el.getAttribute("datetime"));
      if (Number.isNaN(moment.getTime())) continue;
      const options = { year: "numeric", month: "short", day: "numeric", hour: "2-digit", minute: "2-digit",
        timeZoneName: "short" };
      if (el.dataset.local === "seconds") options.second = "2-digit";
      el.textContent = moment.toLocaleString(undefined, options);
    }
  },

  // A box that scrolls sideways takes focus, so the keyboard can scroll it; one that fits is no Tab stop.
  scrollStops(root) {
    for (const box of root.querySelectorAll(".table-box, pre.source, .handout pre")) {
      if (box.scrollWidth > box.clientWidth) box.setAttribute("tabindex", "0");
      else box.removeAttribute("tabindex");
    }
  },

  // Controls that need JavaScript are hidden in the markup and shown here.
  reveal(root) {
    for (const el of root.querySelectorAll("[data-needs-js]")) el.hidden = false;
  },
};
window.shadergrade = shadergrade;

function showFormError(box, text) {
  box.querySelector("#form-error-text").textContent = text;
  const files = box.querySelector("#form-error-files");
  if (files) files.remove(); // the files are still chosen in this page
  box.hidden = false;
  box.focus();
}

function sendWithoutLeaving(form) {
  const box = document.getElementById("form-error");
  const state = document.getElementById("submit-state");
  const button = form.querySelector("button[type=submit]");
  form.addEventListener("submit", async (event) => {
    event.preventDefault();
    button.disabled = true;
    state.textContent = "Sending your submission…";
    try {
      const answer = await fetch(form.action, { method: "POST", body: new FormData(form), credentials: "same-origin" });
      if (answer.ok && /^\/a\/[^/]+\/results\/[^/]+$/.test(new URL(answer.url).pathname)) {
        window.location.assign(answer.url);
        return;
      }
      const page = new DOMParser().parseFromString(await answer.text(), "text/html");
      const said = page.querySelector("#form-error-text") || page.querySelector("#message-text");
      const text = said && said.textContent.trim() ? said.textContent.trim()
        : `The submission was not accepted (HTTP ${answer.status}).`;
      state.textContent = "";
      showFormError(box, text);
    } catch {
      state.textContent = "";
      showFormError(box, "The submission could not be sent: check your connection and submit again.");
    } finally {
      button.disabled = false;
    }
  });
}

function confirmations(root) {
  for (const form of root.querySelectorAll("form[data-confirm]")) {
    form.addEventListener("submit", (event) => {
      if (!window.confirm(form.dataset.confirm)) event.preventDefault();
    });
  }
}

function copyButtons(root) {
  for (const button of root.querySelectorAll("button[data-copy]")) {
    const said = document.getElementById(button.getAttribute("aria-describedby") || "") || null;
    button.addEventListener("click", async () => {
      const texts = [...document.querySelectorAll(button.dataset.copy)].map((el) => el.textContent.trim());
      try {
        await navigator.clipboard.writeText(texts.join("\n"));
        if (said) said.textContent = texts.length > 1 ? `Copied ${texts.length} lines.` : "Copied.";
      } catch {
        if (said) said.textContent = "Copying was refused by the browser: select the text and copy it.";
      }
    });
  }
}

// A table's rows as a CSV file to download (the links exist only in this page, never stored in clear).
function csvDownloads(root) {
  const cell = (text) => (/[",\n]/.test(text) ? `"${text.replaceAll('"', '""')}"` : text);
  for (const link of root.querySelectorAll("a[data-csv-from]")) {
    const table = document.querySelector(link.dataset.csvFrom);
    const rows = [...table.querySelectorAll("tr")].map((tr) =>
      [...tr.children].map((td) => cell((td.dataset.csv ?? td.textContent).trim())).join(","));
    link.href = URL.createObjectURL(new Blob([rows.join("\n") + "\n"], { type: "text/csv" }));
  }
}

shadergrade.localTimes(document);
shadergrade.reveal(document);
shadergrade.scrollStops(document);
window.addEventListener("resize", () => shadergrade.scrollStops(document));
confirmations(document);
copyButtons(document);
csvDownloads(document);
const submitForm = document.getElementById("submit");
if (submitForm) sendWithoutLeaving(submitForm);
const shownError = document.getElementById("form-error");
if (shownError && !shownError.hidden) shownError.focus();
