"""An assignment's handout (Markdown, a small subset) as safe HTML for its page.

Everything is escaped first; the only markup made is headings (below the page's own),
paragraphs, bullet and numbered lists, code blocks (fenced or indented by four spaces), pipe tables, and
inline code, bold, italics and ``https://`` links.  Anything else (raw HTML, images, other link schemes)
shows as the text it is.  A small subset written here rather than a Markdown dependency: a handout needs
no more, and no sanitiser has to be trusted with an author's HTML.
"""

from __future__ import annotations

import re

from markupsafe import Markup, escape

_HEADING = re.compile(r"(#{1,6})\s+(.*?)\s*#*\s*$")
_BULLET = re.compile(r"\s{0,3}[-*+]\s+(.*)")
_NUMBERED = re.compile(r"\s{0,3}\d{1,9}[.)]\s+(.*)")
_RULE = re.compile(r"\s*\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?\s*")
_CODE_SPAN = re.compile(r"(`+)(.+?)\1")
_STRONG = re.compile(r"\*\*(?=\S)(.+?)(?<=\S)\*\*|__(?=\S)(.+?)(?<=\S)__")
_EMPHASIS = re.compile(r"(?<![\w*])\*(?=\S)(.+?)(?<=\S)\*(?![\w*])|(?<!\w)_(?=\S)(.+?)(?<=\S)_(?!\w)")
_LINK = re.compile(r"\[([^\]]+)\]\((https://[^\s()]+)\)")


def inline(text: str) -> Markup:
    """One line's inline markup: code spans (kept literal), then bold, italics and https links."""
    out: list[str] = []
    last = 0
    for span in _CODE_SPAN.finditer(text):
        out.append(_styled(text[last:span.start()]))
        out.append(f"<code>{escape(span.group(2).strip())}</code>")
        last = span.end()
    out.append(_styled(text[last:]))
    return Markup("".join(out))


def _styled(text: str) -> str:
    """Links (their address never styled), then bold and italics, on escaped text."""
    out: list[str] = []
    last = 0
    for link in _LINK.finditer(text):
        out.append(_emphasised(text[last:link.start()]))
        out.append(f'<a href="{escape(link.group(2))}" rel="noopener noreferrer">{_emphasised(link.group(1))}</a>')
        last = link.end()
    out.append(_emphasised(text[last:]))
    return "".join(out)


def _emphasised(text: str) -> str:
    html = _STRONG.sub(lambda m: f"<strong>{m.group(1) or m.group(2)}</strong>", str(escape(text)))
    return _EMPHASIS.sub(lambda m: f"<em>{m.group(1) or m.group(2)}</em>", html)


def _cells(line: str) -> list[str]:
    return [cell.strip() for cell in line.strip().strip("|").split("|")]


def _table(lines: list[str], number: int) -> str:
    """A pipe table in a box that scrolls by itself on a phone (and so takes focus, to scroll by keyboard)."""
    head, body = _cells(lines[0]), [_cells(line) for line in lines[2:]]
    header = "".join(f'<th scope="col">{inline(cell)}</th>' for cell in head)
    rows = "".join("<tr>" + "".join(f"<td>{inline(cell)}</td>" for cell in row) + "</tr>" for row in body)
    return (f'<div class="table-box" role="region" aria-label="Handout table {number}" tabindex="0"><table>'
            f"<thead><tr>{header}</tr></thead><tbody>{rows}</tbody></table></div>")


# A code block or table wider than a phone scrolls inside its box, which then takes focus (scroll by keyboard);
# pages.js drops the Tab stop of a box that fits.
def render_handout(source: str, top: int = 3) -> Markup:
    """The handout as HTML (see the module's docstring for what is kept); its ``#`` headings become ``<h{top}>``
    (the page's own headings are above it), ``##`` the next level, and so on to ``<h6>``."""
    lines = source.replace("\r\n", "\n").split("\n")
    out: list[str] = []
    i = tables = 0
    while i < len(lines):
        line = lines[i]
        if not line.strip():
            i += 1
        elif line.lstrip().startswith("```"):
            end = next((j for j in range(i + 1, len(lines)) if lines[j].lstrip().startswith("```")), len(lines))
            out.append(f'<pre tabindex="0"><code>{escape(chr(10).join(lines[i + 1:end]))}</code></pre>')
            i = end + 1
        elif line.startswith(("    ", "\t")):
            end = i
            while end < len(lines) and (lines[end].startswith(("    ", "\t")) or not lines[end].strip()):
                end += 1
            while not lines[end - 1].strip():
                end -= 1
            block = "\n".join(text[4:] if text.startswith("    ") else text.lstrip("\t") for text in lines[i:end])
            out.append(f'<pre tabindex="0"><code>{escape(block)}</code></pre>')
            i = end
        elif heading := _HEADING.fullmatch(line):
            level = min(len(heading.group(1)) + top - 1, 6)
            out.append(f"<h{level}>{inline(heading.group(2))}</h{level}>")
            i += 1
        elif "|" in line and i + 1 < len(lines) and _RULE.fullmatch(lines[i + 1]):
            end = i + 2
            while end < len(lines) and "|" in lines[end] and lines[end].strip():
                end += 1
            tables += 1
            out.append(_table(lines[i:end], tables))
            i = end
        elif _BULLET.fullmatch(line) or _NUMBERED.fullmatch(line):
            pattern, tag = (_BULLET, "ul") if _BULLET.fullmatch(line) else (_NUMBERED, "ol")
            items: list[str] = []
            while i < len(lines) and lines[i].strip():
                item = pattern.fullmatch(lines[i])
                if item is not None:
                    items.append(item.group(1))
                elif items:
                    items[-1] += " " + lines[i].strip()  # a continuation line
                i += 1
            out.append(f"<{tag}>" + "".join(f"<li>{inline(item)}</li>" for item in items) + f"</{tag}>")
        else:
            end = i
            while end < len(lines) and lines[end].strip() and not _starts_block(lines, end):
                end += 1
            end = max(end, i + 1)
            out.append(f"<p>{inline(' '.join(text.strip() for text in lines[i:end]))}</p>")
            i = end
    return Markup("\n".join(out))


def _starts_block(lines: list[str], i: int) -> bool:
    line = lines[i]
    return bool(line.lstrip().startswith("```") or line.startswith(("    ", "\t")) or _HEADING.fullmatch(line)
                or _BULLET.fullmatch(line) or _NUMBERED.fullmatch(line)
                or ("|" in line and i + 1 < len(lines) and _RULE.fullmatch(lines[i + 1])))
