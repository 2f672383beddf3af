// The slider clips your render (on top) to the left part; the flip button shows one or the other.
for (const controls of document.querySelectorAll(".compare-controls")) {
  const top = controls.previousElementSibling.querySelector(".compare-top");
  const slider = controls.querySelector("[data-slider]");
  const flip = controls.querySelector("[data-flip]");
  const show = (percent) => { top.style.clipPath = `inset(0 ${100 - percent}% 0 0)`; };
  slider.addEventListener("input", () => show(Number(slider.value)));
  flip.addEventListener("click", () => {
    const reference = flip.getAttribute("aria-pressed") !== "true";
    flip.setAttribute("aria-pressed", String(reference));
    flip.textContent = reference ? "Flip to yours" : "Flip to the reference";
    slider.value = reference ? 0 : 100;
    show(Number(slider.value));
  });
  show(Number(slider.value));
}
