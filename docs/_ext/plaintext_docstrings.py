"""Render gtsctl's plain-text docstrings as written, on the way into autodoc.

gtsctl's docstrings are numpydoc whose formulas are plain text: ``|x|`` is an absolute value,
``(A, B)`` tables are aligned columns, and a class may cite the module's reference ``[1]_``.
To reStructuredText ``|x|`` is a substitution, a ragged column a malformed table, and a
citation from another docstring an unknown target.  This hook (``autodoc-process-docstring``)
keeps the text and only changes how it is marked up:

* ``|`` outside inline literals is escaped (``\\|``), so ``|x|`` stays ``|x|``;
* a simple table (rows between ``===`` rules) becomes a literal block, shown as aligned text;
* ``[n]_`` without a ``.. [n]`` in the same docstring becomes plain ``[n]``;
* `` ... `` inside an inline literal of a summary line is kept from ending the sentence
  (autosummary cuts the summary at the first ``. ``).
"""

from __future__ import annotations

import re

_RULE = re.compile(r"^\s*=+(\s+=+)+\s*$")
_LITERAL = re.compile(r"(``.*?``)")
_CITE = re.compile(r"\[(\w+)\]_")


def _escape_pipes(line: str) -> str:
    parts = _LITERAL.split(line)
    return "".join(p if p.startswith("``") else re.sub(r"(?<!\\)\|", r"\\|", p) for p in parts)


def process(app, what, name, obj, options, lines: list[str]) -> None:
    out: list[str] = []
    in_table = False
    in_literal = False
    literal_indent = 0
    targets = {m.group(1) for line in lines for m in re.finditer(r"^\s*\.\. \[(\w+)\]", line)}
    for i, line in enumerate(lines):
        stripped = line.strip()
        indent = len(line) - len(line.lstrip())
        if _RULE.match(line):
            if not in_table:
                in_table = True
                out.extend(["", " " * indent + "::", ""])
                table_rules = 1
            else:
                table_rules += 1
            out.append("    " + line)
            nxt = lines[i + 1] if i + 1 < len(lines) else ""
            if table_rules >= 3 or (table_rules == 2 and not nxt.strip()):
                in_table = False
                out.append("")
            continue
        if in_table:
            out.append("    " + line)
            continue
        if in_literal and stripped and indent <= literal_indent:
            in_literal = False
        if in_literal or stripped.startswith(">>>") or stripped.startswith("..."):
            out.append(line)
            continue
        if stripped.endswith("::"):
            in_literal, literal_indent = True, indent
        line = _escape_pipes(line)
        line = _CITE.sub(lambda m: m.group(0) if m.group(1) in targets else f"[{m.group(1)}]", line)
        line = _LITERAL.sub(lambda m: m.group(1).replace(" ... ", " \u2026 "), line)
        out.append(line)
    lines[:] = out


def setup(app):
    app.connect("autodoc-process-docstring", process)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
