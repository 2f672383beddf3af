// The instructor's tables: sortable columns (the gradebook, a class, a student's submissions), the class
// page's filters by status and lateness, and the waiting count refreshed in place.  Without JavaScript a
// table is shown in its server order and the count as it was when loaded.
"use strict";

function sortable(table) {
  const body = table.tBodies[0];
  const headers = [...table.tHead.rows[0].cells];
  headers.forEach((th, column) => {
    if (!th.dataset.sort) return;
    const button = document.createElement("button");
    button.type = "button";
    button.className = "sort";
    button.textContent = th.textContent;
    th.replaceChildren(button);
    button.addEventListener("click", () => {
      const ascending = th.getAttribute("aria-sort") !== "ascending";
      for (const other of headers) other.removeAttribute("aria-sort");
      th.setAttribute("aria-sort", ascending ? "ascending" : "descending");
      const key = (row) => {
        const cell = row.cells[column];
        const value = cell.dataset.value ?? cell.textContent.trim();
        return th.dataset.sort === "number" ? Number(value) : value.toLowerCase();
      };
      const rows = [...body.rows].filter((row) => row.dataset.empty === undefined);
      rows.sort((a, b) => {
        const [x, y] = [key(a), key(b)];
        const order = x < y ? -1 : x > y ? 1 : 0;
        return ascending ? order : -order;
      });
      body.append(...rows);
    });
  });
}

function filters(table) {
  const status = document.querySelector("[data-filter=status]");
  const late = document.querySelector("[data-filter=late]");
  const count = document.getElementById("filter-count");
  const apply = () => {
    let shown = 0;
    const rows = [...table.tBodies[0].rows].filter((row) => row.dataset.student !== undefined);
    for (const row of rows) {
      const visible = (!status.value || row.dataset.status === status.value) && (!late.checked || row.dataset.late === "1");
      row.hidden = !visible;
      if (visible) shown += 1;
    }
    count.textContent = status.value || late.checked ? `Showing ${shown} of ${rows.length} students.` : "";
  };
  status.addEventListener("change", apply);
  late.addEventListener("change", apply);
}

function pendingCount(el) {
  const tick = async () => {
    try {
      const answer = await fetch(el.dataset.poll, { credentials: "same-origin", cache: "no-store" });
      if (answer.ok) {
        const text = String((await answer.json()).pending);
        if (el.textContent !== text) el.textContent = text;
      }
    } catch {
      // the service may be restarting; the next tick tries again
    }
    window.setTimeout(tick, 5000);
  };
  window.setTimeout(tick, 5000);
}

for (const table of document.querySelectorAll("table[data-sortable]")) sortable(table);
const classTable = document.getElementById("class");
if (classTable && document.querySelector("[data-filter=status]")) filters(classTable);
const waiting = document.getElementById("pending-count");
if (waiting) pendingCount(waiting);
