"""Mutation operators over GLSL source: small, plausible wrong versions of an assignment's reference shaders.

A program of the manifest is a pair of sources compiled with ``defines``.  Its sources are first
*flattened* (the ``#if``/``#ifdef`` switches resolved for those defines, inactive lines left blank so
every line keeps its number), then each operator finds its sites in the tokens of one file and
rewrites one site at a time.  Operators know GLSL, not the exercise: the only data they read from the
manifest are the uniforms' published defaults and roles (hard-coding, swapped quantities).

The operators (``OPERATORS``):

=================  ==========================================================================
constant           a float literal ×(1−ε), ×(1+ε), +ε
exponent           the exponent of ``pow(x, e)``: e+1, e−1, e×½, e×2
drop_call          ``normalize(x)``, ``max(x, y)``, ``min(x, y)``, ``clamp(x, a, b)`` → ``x``
clamp_form         ``max(x, c)`` → ``abs(x)``, ``clamp(x, ε, 1)``; ``clamp(x, a, b)`` → ``max(x, a)``
negate             an argument of ``dot``/``reflect``/``normalize``/… negated, or its minus removed
                   (``reflect(-L, N)`` → ``reflect(L, N)``)
swap               the arguments of ``reflect``/``cross``/``step`` swapped; ``a - b`` → ``b - a``
swap_uniform       one use of a uniform replaced by another uniform of the same role and type
distance_power     ``d * d`` → ``d``, ``(1.0 + d * d)``, ``max(d * d, 1.0)``; ``dot(v, v)`` → ``length(v)``
wrap               ``dot(a, b)`` → ``(dot(a, b) + w) / (1 + w)`` (wrap lighting, w = 0.1)
hard_code          one use of a uniform replaced by its published default value
drop_factor        one operand of a product dropped (``k_s * lobe`` → ``lobe``)
drop_divisor       a divisor dropped (``c / (d * d)`` → ``c``)
drop_term          one operand of a sum dropped; a ``+=`` statement removed
to_vertex          a fragment-shader local computed from varyings and uniforms moved to the vertex
                   stage and interpolated (``vec3 V = normalize(camera_pos - v_position)``)
=================  ==========================================================================

A rewrite that does not compile is kept (the analysis counts it as stillborn); two sites whose
rewrites give the same program are one mutant.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace

from grader.assignment import Assignment, ReferenceProgram
from grader.glsl import blank_comments, declarations

DEFAULT_EPSILON = 0.1
WRAP = 0.1  # the wrap-lighting offset of the near miss: (N·L + 0.1) / 1.1

# --- flattening the preprocessor switches ------------------------------------------------------------

_DIRECTIVE = re.compile(r"^\s*#\s*(\w+)\s*(.*?)\s*$")
_DEFINE = re.compile(r"(\w+)(?:\s+(.*))?$")
_PP_TOKEN = re.compile(r"\s*(defined|\d+|[A-Za-z_]\w*|&&|\|\||==|!=|<=|>=|[-+*/%()<>!])")


def _pp_value(expression: str, macros: dict[str, str]) -> bool:
    """The truth of an ``#if``/``#elif`` expression (integers, ``defined``, macros, C operators)."""
    out, rest = [], expression.strip()
    tokens = []
    while rest:
        m = _PP_TOKEN.match(rest)
        if not m:
            raise ValueError(f"cannot evaluate #if {expression!r}")
        tokens.append(m.group(1))
        rest = rest[m.end():].strip()
    i = 0
    while i < len(tokens):
        tok = tokens[i]
        if tok == "defined":
            j = i + 1
            paren = j < len(tokens) and tokens[j] == "("
            name = tokens[j + 1] if paren else tokens[j]
            out.append("1" if name in macros else "0")
            i = j + (3 if paren else 1)
            continue
        if re.match(r"[A-Za-z_]", tok):
            value = macros.get(tok, "0").strip() or "1"
            out.append(value if value.isdigit() else "0")
        else:
            out.append({"&&": " and ", "||": " or ", "!": " not ", "/": "//"}.get(tok, tok))
        i += 1
    tree = ast.parse(" ".join(out), mode="eval")
    allowed = (ast.Expression, ast.BoolOp, ast.BinOp, ast.UnaryOp, ast.Compare, ast.Constant, ast.operator,
               ast.boolop, ast.unaryop, ast.cmpop)
    if not all(isinstance(node, allowed) for node in ast.walk(tree)):
        raise ValueError(f"cannot evaluate #if {expression!r}")
    return bool(eval(compile(tree, "<#if>", "eval"), {"__builtins__": {}}))  # noqa: S307 - checked above


def flatten(text: str, defines: Sequence[str]) -> str:
    """The source as the compiler sees it with ``defines``: conditional directives and inactive lines
    become empty lines (so every line keeps its number); other directives stay."""
    macros: dict[str, str] = {}
    for d in defines:
        name, _, value = d.partition("=")
        macros[name.strip()] = value
    # Each open conditional: (this branch active, some branch taken, the enclosing region active).
    stack: list[tuple[bool, bool, bool]] = []
    active = True
    lines = []
    for line in text.split("\n"):
        m = _DIRECTIVE.match(line)
        word, rest = (m.group(1), re.sub(r"//.*", "", m.group(2))) if m else ("", "")
        if word in ("if", "ifdef", "ifndef"):
            name = (rest.split() or [""])[0]
            truth = (name in macros if word == "ifdef" else name not in macros if word == "ifndef"
                     else _pp_value(rest, macros))
            stack.append((active and truth, truth, active))
        elif word in ("elif", "else") and stack:
            _, taken, outer = stack[-1]
            truth = not taken and (word == "else" or _pp_value(rest, macros))
            stack[-1] = (outer and truth, taken or truth, outer)
        elif word == "endif" and stack:
            stack.pop()
        else:
            if active and word == "define":
                found = _DEFINE.match(rest)
                if found:
                    macros[found.group(1)] = found.group(2) or ""
            elif active and word == "undef":
                macros.pop(rest.strip(), None)
            lines.append(line if active else "")
            continue
        active = stack[-1][0] if stack else True
        lines.append("")
    return "\n".join(lines)


# --- tokens ------------------------------------------------------------------------------------------

_TOKEN = re.compile(r"(?P<number>(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?[fFuU]?|0[xX][0-9a-fA-F]+[uU]?)"
                    r"|(?P<ident>[A-Za-z_]\w*)"
                    r"|(?P<op>\+\+|--|<<=|>>=|<<|>>|[-+*/%<>=!&|^]=|&&|\|\||\^\^|[-+*/%<>=!&|^~?:;,.()\[\]{}])")


@dataclass(frozen=True)
class Token:
    kind: str  # number, ident, op
    text: str
    start: int
    end: int


def tokenize(text: str) -> list[Token]:
    """The tokens of code (comments and preprocessor lines skipped), with their offsets in ``text``."""
    clean = blank_comments(text)
    clean = re.sub(r"(?m)^[ \t]*#.*$", lambda m: " " * len(m.group(0)), clean)
    out = []
    for m in _TOKEN.finditer(clean):
        kind = m.lastgroup
        assert kind is not None
        out.append(Token(kind, m.group(0), m.start(), m.end()))
    return out


_OPEN, _CLOSE = {"(": ")", "[": "]", "{": "}"}, {")": "(", "]": "[", "}": "{"}


def _match_forward(tokens: Sequence[Token], i: int) -> int:
    """Index of the bracket closing the one at ``i``."""
    depth = 0
    for j in range(i, len(tokens)):
        if tokens[j].text in _OPEN:
            depth += 1
        elif tokens[j].text in _CLOSE:
            depth -= 1
            if depth == 0:
                return j
    raise ValueError("unbalanced brackets")


def _match_backward(tokens: Sequence[Token], j: int) -> int:
    depth = 0
    for i in range(j, -1, -1):
        if tokens[i].text in _CLOSE:
            depth += 1
        elif tokens[i].text in _OPEN:
            depth -= 1
            if depth == 0:
                return i
    raise ValueError("unbalanced brackets")


def _is_value_end(tok: Token) -> bool:
    return tok.kind in ("ident", "number") or tok.text in (")", "]")


def _binary(tokens: Sequence[Token], i: int) -> bool:
    """Whether the ``+``/``-`` at ``i`` is a binary operator (a value precedes it)."""
    return i > 0 and _is_value_end(tokens[i - 1]) and tokens[i - 1].text not in _KEYWORDS


_KEYWORDS = {"return", "if", "else", "for", "while", "do", "in", "out", "uniform", "const"}


def primary_right(tokens: Sequence[Token], i: int) -> int:
    """The end (exclusive) of the primary expression starting at ``i``: unary signs, a name, call,
    literal or parenthesised group, then ``.member`` and ``[index]``; ``i`` when there is none."""
    j = i
    while j < len(tokens) and tokens[j].text in ("-", "+", "!"):
        j += 1
    if j >= len(tokens):
        return i
    tok = tokens[j]
    if tok.text == "(":
        j = _match_forward(tokens, j) + 1
    elif tok.kind == "ident" and tok.text not in _KEYWORDS:
        j += 1
        if j < len(tokens) and tokens[j].text == "(":
            j = _match_forward(tokens, j) + 1
    elif tok.kind == "number":
        j += 1
    else:
        return i
    while j < len(tokens):
        if tokens[j].text == "." and j + 1 < len(tokens) and tokens[j + 1].kind == "ident":
            j += 2
        elif tokens[j].text == "[":
            j = _match_forward(tokens, j) + 1
        else:
            break
    return j


def primary_left(tokens: Sequence[Token], j: int) -> int:
    """The start of the primary expression ending at ``j`` (inclusive); ``j + 1`` when there is none."""
    i = j
    while i >= 0:
        tok = tokens[i]
        if tok.text == "]":
            i = _match_backward(tokens, i) - 1
            continue
        if tok.text == ")":
            i = _match_backward(tokens, i)
            if i > 0 and tokens[i - 1].kind == "ident" and tokens[i - 1].text not in _KEYWORDS:
                i -= 1
        elif tok.kind in ("ident", "number") and tok.text not in _KEYWORDS:
            pass
        else:
            return j + 1
        if i >= 2 and tokens[i - 1].text == "." and _is_value_end(tokens[i - 2]):
            j_member = i - 2
            i = j_member
            continue
        return i
    return j + 1


def _product_right(tokens: Sequence[Token], i: int) -> int:
    j = primary_right(tokens, i)
    while j > i and j < len(tokens) and tokens[j].text in ("*", "/", "%"):
        k = primary_right(tokens, j + 1)
        if k == j + 1:
            break
        j = k
    return j


def _product_left(tokens: Sequence[Token], j: int) -> int:
    i = primary_left(tokens, j)
    while i <= j and i >= 2 and tokens[i - 1].text in ("*", "/", "%"):
        k = primary_left(tokens, i - 2)
        if k > i - 2:
            break
        i = k
    # a unary sign directly before the product belongs to it when nothing with a value precedes it
    while i > 0 and tokens[i - 1].text in ("-", "+") and not _binary(tokens, i - 1):
        i -= 1
    return i


@dataclass(frozen=True)
class Call:
    """A call ``name(arg, ...)``: token indices of the name and the closing parenthesis, and each
    argument's token range [start, end)."""

    name: str
    first: int
    last: int
    args: tuple[tuple[int, int], ...]


def calls(tokens: Sequence[Token], names: set[str] | None = None) -> Iterator[Call]:
    """Every call (of the given names), outer calls first."""
    for i, tok in enumerate(tokens):
        if tok.kind != "ident" or i + 1 >= len(tokens) or tokens[i + 1].text != "(":
            continue
        if names is not None and tok.text not in names:
            continue
        if i > 0 and tokens[i - 1].kind == "ident" and tokens[i - 1].text != "return":
            continue  # a declaration: `float lobe(` is no call
        close = _match_forward(tokens, i + 1)
        args, start, depth = [], i + 2, 0
        for k in range(i + 2, close):
            t = tokens[k].text
            if t in _OPEN:
                depth += 1
            elif t in _CLOSE:
                depth -= 1
            elif t == "," and depth == 0:
                args.append((start, k))
                start = k + 1
        if start < close:
            args.append((start, close))
        yield Call(tok.text, i, close, tuple(args))


# --- the files of a program ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Unit:
    """One flattened source file of a program."""

    file: str
    stage: str  # vertex, fragment
    text: str
    tokens: tuple[Token, ...]

    def span(self, first: int, end: int) -> tuple[int, int]:
        """Character offsets of the tokens [first, end)."""
        return self.tokens[first].start, self.tokens[end - 1].end

    def snippet(self, first: int, end: int) -> str:
        a, b = self.span(first, end)
        return self.text[a:b]

    def line(self, offset: int) -> int:
        return self.text.count("\n", 0, offset) + 1


@dataclass(frozen=True)
class ProgramText:
    """A reference program with its sources flattened for its defines."""

    id: str
    vertex: Unit
    fragment: Unit

    def units(self) -> tuple[Unit, Unit]:
        return self.vertex, self.fragment


def program_text(program: ReferenceProgram) -> ProgramText:
    """Flatten a manifest program (or mistake variant)."""
    units = []
    for stage, name, text, defines in (("vertex", program.vertex, program.vertex_source, program.vertex_defines),
                                       ("fragment", program.fragment, program.fragment_source, program.defines)):
        flat = flatten(text, defines)
        units.append(Unit(name, stage, flat, tuple(tokenize(flat))))
    return ProgramText(program.id, units[0], units[1])


# --- mutants -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Edit:
    """Replace characters [start, end) of one file by ``text``."""

    file: str
    start: int
    end: int
    text: str


@dataclass(frozen=True)
class Mutant:
    """One wrong version of a program: what changed, where, and the edits that make it."""

    operator: str
    program: str
    file: str
    line: int
    before: str
    after: str
    edits: tuple[Edit, ...]
    id: str = ""
    # A checked-in mutant: the tasks that must fail, and why it is known to survive today (if it is).
    kills: tuple[str, ...] = ()
    survives: str | None = None
    name: str = ""

    def sources(self, program: ProgramText) -> dict[str, str]:
        """The program's flattened sources with the edits applied, by file name."""
        out = {u.file: u.text for u in program.units()}
        for edit in sorted(self.edits, key=lambda e: (e.file, -e.start)):
            text = out[edit.file]
            out[edit.file] = text[:edit.start] + edit.text + text[edit.end:]
        return out

    def describe(self) -> str:
        """``operator file:line `before` → `after```."""
        return f"{self.operator} {self.file}:{self.line} `{_short(self.before)}` → `{_short(self.after)}`"


def _short(text: str, limit: int = 70) -> str:
    one = " ".join(text.split())
    return one if len(one) <= limit else one[:limit - 1] + "…"


@dataclass
class Context:
    """What the operators know beyond the source: the assignment's uniforms, and ε."""

    assignment: Assignment
    epsilon: float = DEFAULT_EPSILON


@dataclass(frozen=True)
class Site:
    """One rewrite found by an operator: replace [start, end) by ``text``; ``extra`` edits elsewhere."""

    start: int
    end: int
    text: str
    extra: tuple[Edit, ...] = ()


Operator = Callable[[Unit, ProgramText, Context], Iterator[Site]]


def _literal(value: float) -> str:
    text = f"{value:.6g}"
    return text if any(c in text for c in ".e") else text + ".0"


def _parse_number(text: str) -> float | None:
    raw = text.rstrip("fFuU")
    if "." not in raw and "e" not in raw.lower():
        return None  # integers: indices, locations, loop bounds
    return float(raw)


def _replace(unit: Unit, first: int, end: int, text: str) -> Site:
    a, b = unit.span(first, end)
    return Site(a, b, text)


def op_constant(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    eps = ctx.epsilon
    for i, tok in enumerate(unit.tokens):
        value = _parse_number(tok.text) if tok.kind == "number" else None
        if value is None:
            continue
        if value != 0.0:
            yield _replace(unit, i, i + 1, _literal(value * (1 - eps)))
            yield _replace(unit, i, i + 1, _literal(value * (1 + eps)))
        yield _replace(unit, i, i + 1, _literal(value + eps))


def op_exponent(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    for call in calls(unit.tokens, {"pow"}):
        if len(call.args) != 2:
            continue
        a, b = call.args[1]
        text = unit.snippet(a, b)
        group = text if b - a == 1 or primary_right(unit.tokens, a) == b else f"({text})"
        for change in (" + 1.0", " - 1.0", " * 0.5", " * 2.0"):
            yield _replace(unit, a, b, group + change)


def _is_literal(unit: Unit, arg: tuple[int, int]) -> bool:
    a, b = arg
    toks = [t for t in unit.tokens[a:b] if t.text not in ("-", "+")]
    return len(toks) == 1 and toks[0].kind == "number"


def op_drop_call(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    for call in calls(unit.tokens, {"normalize", "max", "min", "clamp"}):
        if call.name == "normalize" and len(call.args) == 1:
            keep = [call.args[0]]
        elif call.name in ("max", "min") and len(call.args) == 2:
            keep = [arg for arg in call.args if not _is_literal(unit, arg)]
        elif call.name == "clamp" and len(call.args) == 3:
            keep = [call.args[0]]
        else:
            continue
        for a, b in keep:
            yield _replace(unit, call.first, call.last + 1, f"({unit.snippet(a, b)})")


def op_clamp_form(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    eps = _literal(ctx.epsilon)
    for call in calls(unit.tokens, {"max", "clamp"}):
        if call.name == "max" and len(call.args) == 2:
            for value, other in ((call.args[0], call.args[1]), (call.args[1], call.args[0])):
                if _is_literal(unit, other) and not _is_literal(unit, value):
                    x = unit.snippet(*value)
                    yield _replace(unit, call.first, call.last + 1, f"abs({x})")
                    yield _replace(unit, call.first, call.last + 1, f"clamp({x}, {eps}, 1.0)")
        elif call.name == "clamp" and len(call.args) == 3:
            x, low = unit.snippet(*call.args[0]), unit.snippet(*call.args[1])
            yield _replace(unit, call.first, call.last + 1, f"max({x}, {low})")


_GEOMETRIC = {"dot", "reflect", "refract", "normalize", "cross", "faceforward"}


def op_negate(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    for call in calls(unit.tokens, _GEOMETRIC):
        for a, b in call.args[:2]:
            if unit.tokens[a].text == "-" and primary_right(unit.tokens, a + 1) == b:
                yield _replace(unit, a, b, unit.snippet(a + 1, b))
            else:
                text = unit.snippet(a, b)
                yield _replace(unit, a, b, f"-{text}" if primary_right(unit.tokens, a) == b else f"-({text})")


def op_swap(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    for call in calls(unit.tokens, {"reflect", "refract", "cross", "step"}):
        if len(call.args) >= 2:
            (a1, b1), (a2, b2) = call.args[:2]
            start, end = unit.span(a1, b2)
            yield Site(start, end, f"{unit.snippet(a2, b2)}, {unit.snippet(a1, b1)}")
    toks = unit.tokens
    for i, tok in enumerate(toks):
        if tok.text != "-" or not _binary(toks, i):
            continue
        left, right = primary_left(toks, i - 1), primary_right(toks, i + 1)
        if left > i - 1 or right == i + 1:
            continue
        if (left > 0 and toks[left - 1].text in ("*", "/", ".", "-")) or (right < len(toks) and toks[right].text in
                                                                            ("*", "/")):
            continue  # part of a product or a longer difference: a - b is not an operand pair there
        if toks[left].kind == "number" or toks[i + 1].kind == "number":
            continue
        start, end = unit.span(left, right)
        yield Site(start, end, f"{unit.snippet(i + 1, right)} - {unit.snippet(left, i)}")


def _unit_uniforms(unit: Unit, ctx: Context) -> dict[str, tuple[str, str]]:
    """Uniform names declared in the unit that are quantities of the assignment: name → (id, type)."""
    out = {}
    for decl in declarations(unit.text):
        if decl.qualifier != "uniform":
            continue
        for q in ctx.assignment.quantities:
            if decl.name == q.id or decl.name in q.aliases:
                out[decl.name] = (q.id, decl.type)
    return out


def _uses(unit: Unit, names: set[str]) -> Iterator[int]:
    """Token indices where one of ``names`` is used (not declared)."""
    toks = unit.tokens
    for i, tok in enumerate(toks):
        declared = i > 0 and toks[i - 1].kind == "ident" and toks[i - 1].text != "return"
        if tok.kind == "ident" and tok.text in names and not declared and not (i > 0 and toks[i - 1].text == "."):
            yield i


def op_swap_uniform(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    uniforms = _unit_uniforms(unit, ctx)
    for i in _uses(unit, set(uniforms)):
        qid, kind = uniforms[unit.tokens[i].text]
        role = ctx.assignment.quantity(qid).role
        if role in ("matrix", "camera"):
            continue
        for other, (oid, okind) in uniforms.items():
            if other != unit.tokens[i].text and okind == kind and ctx.assignment.quantity(oid).role == role:
                yield _replace(unit, i, i + 1, other)


def op_hard_code(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    uniforms = _unit_uniforms(unit, ctx)
    defaults = dict(ctx.assignment.defaults)
    for i in _uses(unit, set(uniforms)):
        qid, kind = uniforms[unit.tokens[i].text]
        default = defaults.get(qid)
        if default is None or isinstance(default, str):  # a texture: no literal stands for it
            continue
        values = list(default)
        if kind == "vec4" and len(values) == 3:
            values.append(1.0 if ctx.assignment.quantity(qid).role in ("position", "color") else 0.0)
        if kind == "float" and len(values) == 1:
            text = _literal(values[0])
        elif kind.startswith("vec") and int(kind[3:]) == len(values):
            text = f"{kind}({', '.join(_literal(v) for v in values)})"
        else:
            continue
        yield _replace(unit, i, i + 1, text)


def op_distance_power(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    toks = unit.tokens
    for i, tok in enumerate(toks):
        if tok.text != "*":
            continue
        left, right = primary_left(toks, i - 1), primary_right(toks, i + 1)
        if left > i - 1 or right == i + 1 or unit.snippet(left, i) != unit.snippet(i + 1, right):
            continue
        if toks[left].kind == "number":
            continue
        d, square = unit.snippet(left, i), unit.snippet(left, right)
        for text in (d, f"(1.0 + {square})", f"max({square}, 1.0)"):
            yield _replace(unit, left, right, text)
    for call in calls(toks, {"dot"}):
        if len(call.args) == 2 and unit.snippet(*call.args[0]) == unit.snippet(*call.args[1]):
            yield _replace(unit, call.first, call.last + 1, f"length({unit.snippet(*call.args[0])})")


def op_wrap(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    w = _literal(WRAP)
    for call in calls(unit.tokens, {"dot"}):
        text = unit.snippet(call.first, call.last + 1)
        yield _replace(unit, call.first, call.last + 1, f"(({text} + {w}) / {_literal(1 + WRAP)})")


def op_drop_factor(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    toks = unit.tokens
    for i, tok in enumerate(toks):
        if tok.text != "*" or not (i > 0 and _is_value_end(toks[i - 1])):
            continue
        left, right = primary_left(toks, i - 1), primary_right(toks, i + 1)
        if left > i - 1 or right == i + 1:
            continue
        start, _ = unit.span(left, i)
        yield Site(start, unit.span(i + 1, right)[0], "")  # keep the right factor
        yield Site(unit.span(left, i)[1], unit.span(i + 1, right)[1], "")  # keep the left factor


def op_drop_divisor(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    toks = unit.tokens
    for i, tok in enumerate(toks):
        if tok.text != "/" or not (i > 0 and _is_value_end(toks[i - 1])):
            continue
        right = primary_right(toks, i + 1)
        if right > i + 1:
            yield Site(toks[i - 1].end, unit.span(i + 1, right)[1], "")


_TERM_STOP = {",", ";", "(", ")", "[", "]", "{", "}", "=", "+=", "-=", "*=", "/=", "?", ":", "<", ">", "<=", ">=",
              "==", "!=", "&&", "||", "return"}


def op_drop_term(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    toks = unit.tokens
    for i, tok in enumerate(toks):
        if tok.text in ("+", "-") and _binary(toks, i):
            left, right = _product_left(toks, i - 1), _product_right(toks, i + 1)
            if left > i - 1 or right == i + 1:
                continue
            before = toks[left - 1].text if left > 0 else ";"
            after = toks[right].text if right < len(toks) else ";"
            if before not in _TERM_STOP and before not in ("+", "-"):
                continue
            if after not in _TERM_STOP and after not in ("+", "-"):
                continue
            yield Site(toks[i - 1].end, unit.span(i + 1, right)[1], "")  # keep the left operand
            if tok.text == "+":
                yield Site(unit.span(left, i)[0], toks[i + 1].start, "")  # keep the right operand
        elif tok.text == "+=" and i > 0 and toks[i - 1].kind == "ident":
            end = next(k for k in range(i, len(toks)) if toks[k].text == ";")
            start = i - 1
            yield Site(toks[start].start, toks[end].end, "")


_TYPES = {"float", "vec2", "vec3", "vec4"}
_BUILTINS = {"normalize", "length", "distance", "dot", "cross", "max", "min", "clamp", "abs", "pow", "sqrt",
             "inversesqrt", "reflect", "mix", "vec2", "vec3", "vec4", "float", "mat3", "mat4", "exp", "log",
             "sign", "step", "smoothstep", "faceforward"}


def _main_body(unit: Unit) -> tuple[int, int] | None:
    """Token indices of main's braces."""
    toks = unit.tokens
    for i in range(len(toks) - 3):
        if toks[i].text == "void" and toks[i + 1].text == "main" and toks[i + 2].text == "(":
            close = _match_forward(toks, i + 2)
            if close + 1 < len(toks) and toks[close + 1].text == "{":
                return close + 1, _match_forward(toks, close + 1)
    return None


def _line_end(text: str, offset: int) -> int:
    end = text.find("\n", offset)
    return len(text) if end < 0 else end


def op_to_vertex(unit: Unit, program: ProgramText, ctx: Context) -> Iterator[Site]:
    if unit.stage != "fragment":
        return
    vertex = program.vertex
    body, vbody = _main_body(unit), _main_body(vertex)
    if body is None or vbody is None:
        return
    decls = declarations(unit.text)
    inputs = {d.name for d in decls if d.qualifier == "in"}
    uniforms = {d.name: d for d in decls if d.qualifier == "uniform"}
    vdecls = declarations(vertex.text)
    outputs = {d.name for d in vdecls if d.qualifier == "out"}
    vuniforms = {d.name for d in vdecls if d.qualifier == "uniform"}
    last_in = max((d.line for d in decls if d.qualifier == "in"), default=None)
    last_out = max((d.line for d in vdecls if d.qualifier in ("out", "uniform")), default=None)
    if last_in is None or last_out is None:
        return
    in_at = _line_end(unit.text, _offset_of_line(unit.text, last_in))
    out_at = _line_end(vertex.text, _offset_of_line(vertex.text, last_out))
    toks = unit.tokens
    open_, close = body
    depth = 0
    for i in range(open_ + 1, close):
        t = toks[i].text
        depth += t in _OPEN
        depth -= t in _CLOSE
        if depth or t not in _TYPES or i + 3 >= close or toks[i + 1].kind != "ident" or toks[i + 2].text != "=":
            continue
        end = next(k for k in range(i + 3, close) if toks[k].text == ";")
        names = {x.text for x in toks[i + 3:end] if x.kind == "ident"}
        if not names & inputs or not names <= inputs | set(uniforms) | _BUILTINS:
            continue
        if not (names & inputs) <= outputs:
            continue
        kind, name, expr = t, toks[i + 1].text, unit.snippet(i + 3, end)
        varying = f"mut_{name}"
        missing = "".join(f"\nuniform {uniforms[u].type} {u};" for u in sorted(names & set(uniforms) - vuniforms))
        start, stop = unit.span(i + 3, end)
        yield Site(start, stop, varying, (
            Edit(unit.file, in_at, in_at, f"\nin {kind} {varying};"),
            Edit(vertex.file, out_at, out_at, f"\nout {kind} {varying};{missing}"),
            Edit(vertex.file, vertex.tokens[vbody[1]].start, vertex.tokens[vbody[1]].start,
                 f"    {varying} = {expr};  // moved from the fragment shader\n"),
        ))


def _offset_of_line(text: str, line: int) -> int:
    offset = 0
    for _ in range(line - 1):
        offset = text.index("\n", offset) + 1
    return offset


OPERATORS: dict[str, Operator] = {
    "constant": op_constant,
    "exponent": op_exponent,
    "drop_call": op_drop_call,
    "clamp_form": op_clamp_form,
    "negate": op_negate,
    "swap": op_swap,
    "swap_uniform": op_swap_uniform,
    "distance_power": op_distance_power,
    "wrap": op_wrap,
    "hard_code": op_hard_code,
    "drop_factor": op_drop_factor,
    "drop_divisor": op_drop_divisor,
    "drop_term": op_drop_term,
    "to_vertex": op_to_vertex,
}


def _site_mutant(operator: str, program: ProgramText, unit: Unit, site: Site) -> Mutant:
    line_start = unit.text.rfind("\n", 0, site.start) + 1
    line_end = _line_end(unit.text, site.end)
    before_line = unit.text[line_start:line_end]
    after_line = unit.text[line_start:site.start] + site.text + unit.text[site.end:line_end]
    edits = (Edit(unit.file, site.start, site.end, site.text), *site.extra)
    return Mutant(operator, program.id, unit.file, unit.line(site.start), before_line.strip(), after_line.strip(),
                  edits)


def generate(programs: Sequence[ProgramText], ctx: Context, operators: Sequence[str] | None = None
             ) -> list[Mutant]:
    """Every mutant of the programs, one site at a time, numbered ``m001``, ``m002``, ….

    A site in code that several programs share (the same file, position and rewrite) is mutated in
    the first program that compiles it only; two rewrites giving the same sources are one mutant.
    """
    chosen = list(operators) if operators else list(OPERATORS)
    unknown = [o for o in chosen if o not in OPERATORS]
    if unknown:
        raise ValueError(f"unknown operator {unknown[0]!r} (one of {', '.join(OPERATORS)})")
    out: list[Mutant] = []
    seen_sites: set[tuple[object, ...]] = set()
    seen_sources: set[tuple[str, tuple[tuple[str, str], ...]]] = set()
    for program in programs:
        for name in chosen:
            for unit in program.units():
                for site in OPERATORS[name](unit, program, ctx):
                    if unit.text[site.start:site.end] == site.text and not site.extra:
                        continue
                    key = (name, unit.file, unit.line(site.start), site.start - unit.text.rfind("\n", 0, site.start),
                           unit.text[site.start:site.end], site.text)
                    if key in seen_sites:
                        continue
                    seen_sites.add(key)
                    mutant = _site_mutant(name, program, unit, site)
                    sources = (program.id, tuple(sorted(mutant.sources(program).items())))
                    if sources in seen_sources:
                        continue
                    seen_sources.add(sources)
                    out.append(mutant)
    return [replace(m, id=f"m{i + 1:03d}") for i, m in enumerate(out)]
