"""report.md -> a self-contained report.html (figures embedded as base64 PNG).

Converts only the Markdown subset the report itself writes (headings, paragraphs,
pipe tables, ``![alt](path)`` images, ``- `` lists, ``**bold**`` and ```code```), so
no Markdown dependency is needed. A table of contents after the title links to every
``##`` section (each gets an ``id`` from its text). A figure whose file is missing (its step failed) is
shown as a visible note, never as a broken external link: the HTML references no file.
"""
from __future__ import annotations

import base64
import html
import re
from pathlib import Path

_CSS = """body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;font-size:12px;margin:0.5em 0 1.2em;display:block;overflow-x:auto}
th,td{border:1px solid #ccc;padding:2px 6px;text-align:right;white-space:nowrap}
th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}
img{max-width:100%;border:1px solid #eee;margin:0.5em 0}code{background:#f4f4f4;padding:0 3px}
.missing{color:#b00;font-style:italic}h1,h2{border-bottom:1px solid #ddd}
nav.toc{border:1px solid #ddd;padding:0.3em 1em;margin:1em 0}nav.toc li{margin:0.1em 0}"""


def _slug(text: str, taken: set) -> str:
    """An HTML id from a heading's text (lower case, runs of other characters as '-'), unique."""
    base = re.sub(r"[^a-z0-9]+", "-", re.sub(r"[`*]", "", text).lower()).strip("-") or "section"
    slug, n = base, 2
    while slug in taken:
        slug, n = f"{base}-{n}", n + 1
    taken.add(slug)
    return slug


def _inline(text: str) -> str:
    t = html.escape(text, quote=False)
    t = re.sub(r"`([^`]+)`", r"<code>\1</code>", t)
    return re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", t)


def _image(alt: str, src: str, base: Path, wording=str) -> str:
    p = (base / src)
    if not p.is_file():
        return wording(f'<p class="missing">[figure {html.escape(src)} not produced in this run (a quick=True or engine-filtered run leaves it out; a failed step is listed under Run status)]</p>')
    data = base64.b64encode(p.read_bytes()).decode("ascii")
    return f'<p><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}"></p>'


def _table(lines: list[str]) -> str:
    def cells(line):
        return [c.strip() for c in line.strip().strip("|").split("|")]
    head = cells(lines[0])
    out = ["<table><thead><tr>" + "".join(f"<th>{_inline(c)}</th>" for c in head) + "</tr></thead><tbody>"]
    for line in lines[2:]:
        out.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in cells(line)) + "</tr>")
    return "\n".join(out) + "</tbody></table>"


def markdown_to_html(md: str, base_dir: Path, title: str = "hertz-head-drop report", wording=str) -> str:
    """The report's Markdown as one HTML page (images from ``base_dir``, a missing one's note worded)."""
    base_dir = Path(base_dir)
    body: list[str] = []
    lines = md.splitlines()
    i = 0
    para: list[str] = []
    toc: list[str] = []
    taken: set = set()
    title_at = None   # the table of contents goes after the first h1

    def flush():
        if para:
            body.append("<p>" + _inline(" ".join(para)) + "</p>")
            para.clear()

    while i < len(lines):
        line = lines[i]
        m_img = re.fullmatch(r"\s*!\[([^\]]*)\]\(([^)]+)\)\s*", line)
        m_h = re.match(r"(#{1,6}) (.*)", line)
        if not line.strip():
            flush()
        elif m_h:
            flush()
            n = len(m_h.group(1))
            if n == 2:
                sid = _slug(m_h.group(2), taken)
                toc.append(f'<li><a href="#{sid}">{_inline(m_h.group(2))}</a></li>')
                body.append(f'<h2 id="{sid}">{_inline(m_h.group(2))}</h2>')
            else:
                body.append(f"<h{n}>{_inline(m_h.group(2))}</h{n}>")
                if n == 1 and title_at is None:
                    title_at = len(body)
        elif m_img:
            flush()
            body.append(_image(m_img.group(1), m_img.group(2), base_dir, wording))
        elif line.startswith("|") and i + 1 < len(lines) and re.fullmatch(r"\|(-+\|)+", lines[i + 1].strip()):
            flush()
            j = i
            while j < len(lines) and lines[j].startswith("|"):
                j += 1
            body.append(_table(lines[i:j]))
            i = j
            continue
        elif line.startswith("- "):
            flush()
            items = []
            while i < len(lines) and lines[i].startswith("- "):
                items.append(f"<li>{_inline(lines[i][2:])}</li>")
                i += 1
            body.append("<ul>" + "".join(items) + "</ul>")
            continue
        else:
            para.append(line.strip())
        i += 1
    flush()
    if toc:
        body.insert(title_at or 0, '<nav class="toc"><strong>Contents</strong><ul>' + "".join(toc) + "</ul></nav>")
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
            f"<style>{_CSS}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")
