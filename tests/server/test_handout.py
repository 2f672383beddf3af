"""The handout renderer: a small Markdown subset, everything else escaped."""

from __future__ import annotations

from grader.assignment import builtin_assignments_dir
from server.web.handout import render_handout


def test_the_markup_a_handout_uses_is_rendered() -> None:
    html = render_handout("# Title\n\nSome **bold**, *italic*, `code <b>` and [docs](https://example.org/a_b_c).\n\n"
                          "- one\n- two\n\n1. first\n2. second\n\n    indented = code;\n\n```\nfenced * code\n```\n\n"
                          "| a | b |\n|---|---|\n| `x` | 2 |\n")
    assert "<h3>Title</h3>" in html
    assert "<strong>bold</strong>" in html and "<em>italic</em>" in html and "<code>code &lt;b&gt;</code>" in html
    assert '<a href="https://example.org/a_b_c" rel="noopener noreferrer">docs</a>' in html
    assert "<ul><li>one</li><li>two</li></ul>" in html and "<ol><li>first</li><li>second</li></ol>" in html
    assert '<pre tabindex="0"><code>indented = code;</code></pre>' in html
    assert '<pre tabindex="0"><code>fenced * code</code></pre>' in html
    assert '<th scope="col">a</th>' in html and "<td><code>x</code></td><td>2</td>" in html


def test_html_and_other_link_schemes_stay_text() -> None:
    html = render_handout('<script>alert(1)</script>\n\n[click](javascript:alert(1)) <img src=x onerror="y">\n\n'
                          '[q](https://e.example/"onmouseover="alert)')
    assert "<script>" not in html and "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "javascript:" in html and "href=\"javascript" not in html and "<img" not in html
    assert 'href="https://e.example/&#34;onmouseover=&#34;alert"' in html  # the quote cannot end the attribute


def test_exercise5s_handout_renders_its_sections_and_tables() -> None:
    html = render_handout((builtin_assignments_dir() / "exercise5" / "handout.md").read_text())
    assert html.count("<table>") == 2 and 'aria-label="Handout table 2"' in html
    assert "<h4>Task 1: the spot light (1 point)</h4>" in html
    assert '<pre tabindex="0"><code>cone = smoothstep(spot_outer, spot_inner, cos_theta)</code></pre>' in html
