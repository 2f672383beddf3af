// The preview against the grader's reference image: the share of pixels within the grader's per-channel
// tolerance, and the result page's signed diff (grader/images.py: orange where yours is brighter, blue where
// darker, over a dimmed reference; Okabe-Ito colours).

const TOO_BRIGHT = [230, 159, 0];
const TOO_DARK = [0, 114, 178];

/** RGBA bytes of an image element (drawn into a scratch canvas; the image is same-origin). */
export function imagePixels(image, size) {
  const scratch = document.createElement("canvas");
  scratch.width = size;
  scratch.height = size;
  const ctx = scratch.getContext("2d", { willReadFrequently: true });
  ctx.drawImage(image, 0, 0, size, size);
  return ctx.getImageData(0, 0, size, size).data;
}

/** {within, pixels}: how many pixels have every channel within `tolerance` (on [0, 1]) of the reference. */
export function matchShare(mine, reference, tolerance) {
  let within = 0;
  const pixels = mine.length / 4;
  const limit = tolerance * 255; // both are 8-bit here; the grader compares floats
  for (let p = 0; p < mine.length; p += 4) {
    if (Math.abs(mine[p] - reference[p]) <= limit && Math.abs(mine[p + 1] - reference[p + 1]) <= limit &&
        Math.abs(mine[p + 2] - reference[p + 2]) <= limit) within += 1;
  }
  return { within, pixels };
}

/** Draw the signed diff of two RGBA byte arrays into a 2D canvas. */
export function drawDiff(canvas, mine, reference, size) {
  const ctx = canvas.getContext("2d");
  const out = ctx.createImageData(size, size);
  for (let p = 0; p < mine.length; p += 4) {
    const delta = ((mine[p] - reference[p]) + (mine[p + 1] - reference[p + 1]) + (mine[p + 2] - reference[p + 2])) / (3 * 255);
    const strength = Math.min(Math.abs(delta) / 0.25, 1);
    const base = ((reference[p] + reference[p + 1] + reference[p + 2]) / 3) * 0.35;
    const colour = delta > 0 ? TOO_BRIGHT : TOO_DARK;
    for (let c = 0; c < 3; c++) out.data[p + c] = Math.round(base * (1 - strength) + colour[c] * strength);
    out.data[p + 3] = 255;
  }
  ctx.putImageData(out, 0, 0);
}
