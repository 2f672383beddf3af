// Which quantity of the assignment feeds each of the student's uniforms and vertex inputs: the grader's rules
// (grader/interface.py) - exact name or alias first, then a normalised name (a leading `u_`, or a `u` before a
// capital, dropped; underscores dropped; case folded) when exactly one quantity has it.

export function normalise(name) {
  let n = name;
  if (n.startsWith("u_")) n = n.slice(2);
  else if (/^u[A-Z]/.test(n)) n = n.slice(1);
  return n.replaceAll("_", "").toLowerCase();
}

export class NameTable {
  constructor(entries) {
    this.exact = new Map();
    this.loose = new Map();
    for (const { id, names } of entries) {
      for (const name of names) {
        this.exact.set(name, id);
        const key = normalise(name);
        if (!this.loose.has(key)) this.loose.set(key, new Set());
        this.loose.get(key).add(id);
      }
    }
  }

  /** The quantity id for a name, or null. */
  resolve(name) {
    const plain = name.replace(/\[0\]$/, "");
    if (this.exact.has(plain)) return this.exact.get(plain);
    const candidates = plain.includes(".") ? [plain.replaceAll(".", "_"), plain.split(".").pop()] : [plain];
    for (const candidate of candidates) {
      if (this.exact.has(candidate)) return this.exact.get(candidate);
      const match = this.loose.get(normalise(candidate));
      if (match && match.size === 1) return [...match][0];
    }
    return null;
  }
}
