"""A report as a list of blocks (headings, paragraphs, tables, figures) -> report.md and a self-contained
report.html (figures embedded as base64 PNG, inline CSS, no external resources)."""

import base64
import html
from dataclasses import dataclass, field
from pathlib import Path

CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.2em;font-size:0.9em}
th,td{border:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#eee}
td:first-child,th:first-child{text-align:left}img{max-width:100%}figure{margin:1em 0}
figcaption{font-size:0.9em;color:#444}.na{color:#a33}"""


@dataclass
class Document:
    """Ordered blocks; figure paths are relative to the report folder."""

    title: str
    blocks: list[tuple] = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> None:
        self.blocks.append(("h", level, text))

    def text(self, text: str) -> None:
        self.blocks.append(("p", text))

    def missing(self, what: str, why: str = "") -> None:
        """The standard line of a section without data."""
        self.blocks.append(("na", f"{what}: not available in this run" + (f" ({why})" if why else "") + "."))

    def link(self, href: str, text: str) -> None:
        """A paragraph that links to a file beside the report (e.g. the replay, view.html)."""
        self.blocks.append(("a", href, text))

    def table(self, columns: list[str], rows: list[list]) -> None:
        self.blocks.append(("table", list(columns), [[str(c) for c in row] for row in rows]))

    def figure(self, path: Path, caption: str) -> None:
        self.blocks.append(("figure", Path(path), caption))

    def markdown(self) -> str:
        lines = [f"# {self.title}", ""]
        for block in self.blocks:
            kind = block[0]
            if kind == "h":
                lines += ["#" * block[1] + " " + block[2], ""]
            elif kind in ("p", "na"):
                lines += [block[1], ""]
            elif kind == "table":
                _, columns, rows = block
                lines.append("| " + " | ".join(_md_cell(c) for c in columns) + " |")
                lines.append("|" + "---|" * len(columns))
                lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows]
                lines.append("")
            elif kind == "a":
                lines += [f"[{block[2]}]({block[1]})", ""]
            elif kind == "figure":
                lines += [f"![{block[2]}]({block[1].name})", "", f"*{block[2]}*", ""]
        return "\n".join(lines)

    def html(self, folder: Path) -> str:
        e = html.escape
        parts = [
            "<!DOCTYPE html>",
            '<html lang="en"><head><meta charset="utf-8">',
            f"<title>{e(self.title)}</title><style>{CSS}</style></head><body>",
            f"<h1>{e(self.title)}</h1>",
        ]
        for block in self.blocks:
            kind = block[0]
            if kind == "h":
                parts.append(f"<h{block[1]}>{e(block[2])}</h{block[1]}>")
            elif kind == "p":
                parts.append(f"<p>{e(block[1])}</p>")
            elif kind == "na":
                parts.append(f'<p class="na">{e(block[1])}</p>')
            elif kind == "a":
                parts.append(f'<p><a href="{e(block[1])}">{e(block[2])}</a></p>')
            elif kind == "table":
                _, columns, rows = block
                head = "".join(f"<th>{e(c)}</th>" for c in columns)
                body = "".join("<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>" for row in rows)
                parts.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
            elif kind == "figure":
                data = base64.b64encode((folder / block[1].name).read_bytes()).decode("ascii")
                parts.append(
                    f'<figure><img alt="{e(block[2])}" src="data:image/png;base64,{data}">'
                    f"<figcaption>{e(block[2])}</figcaption></figure>"
                )
        parts.append("</body></html>")
        return "\n".join(parts)

    def write(self, folder: Path) -> dict[str, Path]:
        """report.md and report.html into `folder` (the figures must already be there)."""
        md, page = folder / "report.md", folder / "report.html"
        md.write_text(self.markdown() + "\n")
        page.write_text(self.html(folder) + "\n")
        return {"md": md, "html": page}


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")
