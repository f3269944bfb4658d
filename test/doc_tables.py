r"""
The tables, headings and links of the markdown docs, read for the tests that keep them true.

A table is a run of lines that start with ``|``: a header row, a ``|---|`` separator and the
rows; cells are split at every ``|`` not escaped as ``\|`` (inside backticks too, as GitHub
renders them), stripped, and the escapes undone. Each table carries the headings it stands
under (``## Published topics``, ...). :func:`anchor` is GitHub's anchor of a heading.
"""

from dataclasses import dataclass, field
import re

_SPLIT = re.compile(r'(?<!\\)\|')
_SEPARATOR = re.compile(r'^\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?\s*$')
_HEADING = re.compile(r'^(#{1,6})\s+(.*?)\s*#*\s*$')
_FENCE = re.compile(r'^\s*(```|~~~)')


@dataclass
class Table:
    """One markdown table: its header cells, its rows (dicts by header), where it stands."""

    header: list
    rows: list
    headings: list = field(default_factory=list)
    line: int = 0

    @property
    def section(self):
        """Return the innermost heading the table stands under ('' before any)."""
        return self.headings[-1] if self.headings else ''

    def column(self, name):
        """Return the cells of the column ``name``, in row order."""
        return [row[name] for row in self.rows]


def cells(line):
    r"""Return the cells of a table line, stripped, with ``\|`` read as ``|``."""
    text = line.strip()
    if text.startswith('|'):
        text = text[1:]
    if text.endswith('|') and not text.endswith('\\|'):
        text = text[:-1]
    return [cell.strip().replace('\\|', '|') for cell in _SPLIT.split(text)]


def lines_outside_code(text):
    """Yield ``(number, line)`` of the lines outside fenced code blocks (numbered from 1)."""
    fenced = False
    for number, line in enumerate(text.splitlines(), 1):
        if _FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            yield number, line


def headings(text):
    """Return ``[(level, title, line)]`` of the markdown headings outside code blocks."""
    found = []
    for number, line in lines_outside_code(text):
        match = _HEADING.match(line)
        if match and not line.startswith('    '):
            found.append((len(match.group(1)), match.group(2), number))
    return found


def tables(text):
    """Return every :class:`Table` of a markdown text, in order."""
    found, stack, block = [], [], []

    def close():
        if len(block) >= 2 and _SEPARATOR.match(block[1][1].strip()):
            header = cells(block[0][1])
            rows = []
            for _, line in block[2:]:
                row = cells(line)
                row += [''] * (len(header) - len(row))
                rows.append(dict(zip(header, row)))
            found.append(Table(header, rows, [title for _, title in stack], block[0][0]))
        block.clear()

    for number, line in lines_outside_code(text):
        if line.lstrip().startswith('|'):
            block.append((number, line))
            continue
        close()
        match = _HEADING.match(line)
        if match:
            level = len(match.group(1))
            while stack and stack[-1][0] >= level:
                stack.pop()
            stack.append((level, match.group(2)))
    close()
    return found


def code_names(cell):
    """Return the texts in backticks of a cell, in order (``a`` of ```a` (x)``)."""
    return re.findall(r'`([^`]+)`', cell)


def anchor(title):
    """
    Return GitHub's anchor of a heading title.

    Lower case; the inline markup characters dropped (backticks, ``*``, links written as
    their text); every character that is not a letter, digit, space, ``-`` or ``_`` removed;
    each space becomes ``-``.
    """
    text = re.sub(r'\[([^\]]*)\]\([^)]*\)', r'\1', title)
    text = text.strip().lower()
    text = re.sub(r'[^\w\- ]', '', text)
    return text.replace(' ', '-')


def anchors(text):
    """Return the anchors of a markdown text's headings, duplicates numbered as GitHub does."""
    seen, result = {}, set()
    for _, title, _ in headings(text):
        base = anchor(title)
        count = seen.get(base, 0)
        result.add(base if count == 0 else f'{base}-{count}')
        seen[base] = count + 1
    return result


_LINK = re.compile(r'(?<!!)\[(?:[^\]\[]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+"[^"]*")?\)')
_IMAGE = re.compile(r'!\[[^\]]*\]\(([^)\s]+)(?:\s+"[^"]*")?\)')


def links(text):
    """Return ``[(line, target)]`` of the links and images outside code (inline code too)."""
    found = []
    for number, line in lines_outside_code(text):
        line = re.sub(r'`[^`]*`', '', line)
        for pattern in (_LINK, _IMAGE):
            found.extend((number, match.group(1)) for match in pattern.finditer(line))
    return found
