"""HTML building blocks of the report: formatted numbers, tables, embedded figures, the page.

Everything returns strings; every piece of text that comes from data is escaped here.
"""

from __future__ import annotations

import base64
import math
from collections.abc import Sequence
from dataclasses import dataclass
from html import escape

_CSS = """
:root { --fg: #1d232a; --muted: #5b6670; --line: #d8dee4; --band: #f4f6f8; --accent: #1f5f99; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--fg); font: 15px/1.5 system-ui, -apple-system, "Segoe UI", sans-serif; }
header { background: #17324d; color: #fff; padding: 1.2rem 2rem 1rem; }
header h1 { margin: 0; font-size: 1.6rem; }
header p { margin: .25rem 0 0; color: #c9d6e2; }
nav { position: sticky; top: 0; z-index: 1; background: #fff; border-bottom: 1px solid var(--line);
      padding: .45rem 2rem; font-size: .9rem; }
nav a { color: var(--accent); text-decoration: none; margin-right: 1.1rem; white-space: nowrap; }
main { max-width: 1240px; margin: 0 auto; padding: 0 2rem 3rem; }
section { border-bottom: 1px solid var(--line); padding: 1.2rem 0 1.6rem; }
h2 { font-size: 1.3rem; margin: .4rem 0 .6rem; }
h3 { font-size: 1.05rem; margin: 1.2rem 0 .4rem; }
p { margin: .4rem 0 .8rem; max-width: 62rem; }
.row { display: flex; flex-wrap: wrap; gap: 1.5rem; align-items: flex-start; }
table { border-collapse: collapse; margin: .3rem 0 1rem; font-size: .9rem; }
caption { caption-side: top; text-align: left; color: var(--muted); padding-bottom: .3rem; }
th, td { padding: .28rem .7rem; border-bottom: 1px solid var(--line); text-align: left; vertical-align: top; }
th { background: var(--band); font-weight: 600; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tbody tr:hover { background: #f9fbfc; }
figure { margin: .5rem 0 1.2rem; }
figure img { max-width: 100%; height: auto; border: 1px solid var(--line); }
figcaption { color: var(--muted); font-size: .88rem; max-width: 62rem; }
.note { border-left: 4px solid #d9a300; background: #fff8e1; padding: .5rem .8rem; max-width: 62rem; }
.note.info { border-color: var(--accent); background: #eef5fb; }
details { margin: .6rem 0; }
summary { cursor: pointer; color: var(--accent); }
pre { background: var(--band); padding: .8rem; overflow: auto; font-size: .8rem; max-height: 36rem; }
"""


def fmt(value: object, digits: int = 3) -> str:
    """A number for people: integers with thousands separators, floats to ``digits`` significant
    digits (no exponent for ordinary magnitudes), None/NaN as an en dash."""
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return f"{value:,}"
    if isinstance(value, float):
        if math.isnan(value):
            return "–"
        if math.isinf(value):
            return "∞" if value > 0 else "−∞"
        if value == 0:
            return "0"
        if abs(value) >= 10 ** digits:
            return f"{round(value):,}"
        if abs(value) < 1e-3:
            return f"{value:.{max(digits - 1, 0)}e}"
        decimals = max(digits - 1 - math.floor(math.log10(abs(value))), 0)
        return f"{value:.{decimals}f}"
    return str(value)


def percent(value: float | None, digits: int = 3) -> str:
    """A fraction as a percentage (``0.25`` -> ``25.0 %``)."""
    return "–" if value is None else f"{fmt(100.0 * value, digits)} %"


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def table(header: Sequence[str], rows: Sequence[Sequence[object]], caption: str | None = None,
          right: Sequence[int] = ()) -> str:
    """A table; numbers are formatted with :func:`fmt` and right-aligned, other cells escaped text
    (right-aligned too in the columns listed in ``right``)."""
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    body = []
    for row in rows:
        cells = []
        for col, value in enumerate(row):
            if _is_number(value) or value is None or col in right:
                cells.append(f'<td class="num">{escape(fmt(value))}</td>')
            else:
                cells.append(f"<td>{escape(fmt(value))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    cap = f"<caption>{escape(caption)}</caption>" if caption else ""
    return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def figure(png: bytes, alt: str, caption: str) -> str:
    """An embedded PNG (base64 data URI, so the page is one self-contained file) with a caption."""
    data = base64.b64encode(png).decode("ascii")
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{escape(alt)}">'
            f"<figcaption>{escape(caption)}</figcaption></figure>")


def paragraph(text: str) -> str:
    return f"<p>{escape(text)}</p>"


def note(text: str, info: bool = False) -> str:
    """A highlighted remark: a warning (default) or, with ``info``, a neutral explanation."""
    return f'<p class="note{" info" if info else ""}">{escape(text)}</p>'


def heading(text: str) -> str:
    return f"<h3>{escape(text)}</h3>"


def row(*blocks: str) -> str:
    """Blocks side by side (wrapping on narrow screens)."""
    return '<div class="row">' + "".join(f"<div>{b}</div>" for b in blocks) + "</div>"


def details(summary: str, text: str) -> str:
    """A collapsed block of preformatted text."""
    return f"<details><summary>{escape(summary)}</summary><pre>{escape(text)}</pre></details>"


@dataclass(frozen=True)
class Section:
    """One section of the page: anchor id, title and body HTML."""

    id: str
    title: str
    body: str


def page(title: str, subtitle: str, sections: Sequence[Section]) -> str:
    """The complete HTML document: header, a navigation bar linking every section, the sections."""
    nav = "".join(f'<a href="#{escape(s.id)}">{escape(s.title)}</a>' for s in sections)
    body = "\n".join(f'<section id="{escape(s.id)}"><h2>{escape(s.title)}</h2>\n{s.body}\n</section>'
                     for s in sections)
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
        f"<title>{escape(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        f"<header><h1>{escape(title)}</h1><p>{escape(subtitle)}</p></header>\n"
        f"<nav>{nav}</nav>\n<main>\n{body}\n</main>\n</body>\n</html>\n"
    )
