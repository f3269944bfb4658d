"""
The README and docs/*.md cannot drift from the repository: links, paths and figures.

* Every relative link (and image) resolves to a file of the repository, and its ``#anchor``
  to a heading of the linked markdown file (GitHub's anchors: ``doc_tables.anchor``).
* Every repository path written in backticks (``bench/soak.py``, ``config/default.yaml``,
  ``ros/node.py`` inside the package) exists inside the repository.
* The generated reports (docs/paper_reproduction.md, docs/beyond_the_paper.md) hold the numbers
  of docs/reproduction_numbers.json, written by the same run: the numbers table, the runtime
  table, and the text of every section of the beyond report that its JSON data regenerates.
* docs/performance.md states each figure with the bench command that prints it: every row of
  a table with a ``command`` column names an existing ``bench/`` script; a table without one
  stands in a section that names exactly one; so does every paragraph with a measured figure
  (``12 ms``, ``1.3×``, ``5 %``, ``4.4 MB``), unless it names its script itself.
* In the README and every doc, a table with a ``figure`` column (headline figures) names an
  existing bench script in every row.
* The sample bag (a generated file, bags/sample) has the size, JointState count, duration,
  overruns and largest gap docs/bags.md states.

What is not checked here: whether a figure in docs/performance.md is what its bench prints now
(the benches measure the machine, not a test's business); the beyond report's design-chart
section, whose text needs the chart object the JSON does not keep.
"""

import json
from pathlib import Path
import re
import types

import doc_tables
import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = [REPO / 'README.md'] + sorted((REPO / 'docs').glob('*.md'))
PACKAGE = REPO / 'crane_absorber'
BENCH = REPO / 'bench'
_PATH = re.compile(r'`((?:\.\./|\./)?[\w.-]+(?:/[\w.-]+)+\.(?:py|md|yaml|yml|json|xml|txt|cfg'
                   r'|rst|sh|png|svg|csv|mcap))(?:::\w+)?`')
_BENCH = re.compile(r'\b(?:bench/)?((?:bench_|soak|accuracy_study)[\w]*\.py)\b')
_FIGURE = re.compile(r'\d(?:[\d.,]*)\s*(?:ms|µs|us|MB|kB|msg/s|×|x real time|%)(?!\w)')


def relative_links():
    for doc in DOCS:
        for line, target in doc_tables.links(doc.read_text()):
            if re.match(r'^[a-zA-Z][\w+.-]*:', target) or target.startswith('//'):
                continue                                  # http:, https:, mailto: ...
            yield doc, line, target


def test_the_docs_have_relative_links():
    assert len(list(relative_links())) >= 10


@pytest.mark.parametrize('doc, line, target', [
    pytest.param(d, n, t, id=f'{d.name}:{n}:{t}') for d, n, t in relative_links()])
def test_every_relative_link_resolves(doc, line, target):
    path, _, fragment = target.partition('#')
    destination = (doc.parent / path).resolve() if path else doc.resolve()
    assert destination.is_relative_to(REPO), f'{doc.name}:{line}: {target} leaves the repository'
    assert destination.exists(), f'{doc.name}:{line}: {target} does not exist'
    if fragment and destination.suffix == '.md':
        anchors = doc_tables.anchors(destination.read_text())
        assert fragment in anchors, f'{doc.name}:{line}: no heading #{fragment} in {path}'


def test_every_path_in_backticks_is_in_the_repository():
    missing = []
    for doc in DOCS:
        for number, line in doc_tables.lines_outside_code(doc.read_text()):
            for match in _PATH.finditer(line):
                path = match.group(1)
                if path.startswith('share/'):            # an install path (<prefix>/share/...)
                    continue
                found = [c.resolve() for c in (REPO / path, doc.parent / path, PACKAGE / path)]
                if not any(c.exists() and c.is_relative_to(REPO) for c in found):
                    missing.append(f'{doc.name}:{number}: {path}')
    assert missing == []


def test_the_link_reader_sees_what_github_links():
    text = ('# A `code` title: *it*\n\n## Dup\n\n## Dup\n\n'
            'see [a](x.md#a-code-title-it), ![i](f.png) and `[not](y.md)`\n'
            '```\n[not](z.md)\n```\n| a | b |\n|---|---|\n| `x \\| y` | [t](t.md) |\n')
    assert doc_tables.anchors(text) == {'a-code-title-it', 'dup', 'dup-1'}
    assert [t for _, t in doc_tables.links(text)] == ['x.md#a-code-title-it', 'f.png', 't.md']
    (table,) = doc_tables.tables(text)
    assert table.rows == [{'a': '`x | y`', 'b': '[t](t.md)'}]
    assert table.headings == ['A `code` title: *it*', 'Dup']


# -- the generated reports ----------------------------------------------------------------------

@pytest.fixture(scope='module')
def numbers():
    return json.loads((REPO / 'docs' / 'reproduction_numbers.json').read_text())


def sections_of(numbers):
    from crane_absorber.report import settings
    return [settings.Section(name, figures=value['figures'], data=value['data'],
                             seconds=value['seconds'])
            for name, value in numbers['sections'].items()]


def test_the_paper_report_holds_the_numbers_of_its_json(numbers):
    from crane_absorber.report import markdown
    text = (REPO / 'docs' / 'paper_reproduction.md').read_text()
    rows = [types.SimpleNamespace(**row) for row in numbers['rows']]
    assert len(rows) >= 25
    assert markdown.table(rows) in text
    assert markdown.timing_table(sections_of(numbers), numbers['total_seconds']) in text
    assert f'{numbers["total_seconds"]:.0f} s in total' in text
    # Each figure's own table repeats rows of the full one, no other.
    full = set(markdown.table(rows).splitlines())
    for table in doc_tables.tables(text):
        if table.header[0] == 'where':
            for row in table.rows:
                line = '| ' + ' | '.join(row[h].replace('|', '\\|') for h in table.header) + ' |'
                assert line in full, line


def test_the_beyond_report_holds_the_numbers_of_its_json(numbers):
    from crane_absorber.report import markdown
    text = (REPO / 'docs' / 'beyond_the_paper.md').read_text()
    lines = set(text.splitlines())
    by = {s.name: s for s in sections_of(numbers)}
    checked = []
    for name, write in markdown.BEYOND_TEXT:
        if name == 'design':                  # needs the chart object, not in the JSON
            continue
        written = [line for line in write(by[name]) if line]
        assert [line for line in written if line not in lines] == [], name
        checked.append(name)
    assert len(checked) >= 4, checked
    assert markdown.timing_table(sections_of(numbers), numbers['total_seconds']) in text


# -- docs/performance.md ------------------------------------------------------------------------

PERFORMANCE = REPO / 'docs' / 'performance.md'


def bench_scripts(text):
    """Return the bench scripts ``text`` names, each checked to exist in bench/."""
    names = set(_BENCH.findall(text))
    for name in names:
        assert (BENCH / name).is_file(), f'bench/{name} does not exist'
    return names


def sections(text):
    """Return ``{heading: text}`` of the ``##`` and ``###`` sections of a markdown text."""
    parts, title = {}, ''
    for line in text.splitlines():
        match = re.match(r'^#{2,3} (.*)', line)
        if match:
            title = match.group(1)
        parts[title] = parts.get(title, '') + line + '\n'
    return parts


def test_every_benchmark_figure_names_its_command():
    text = PERFORMANCE.read_text()
    by_section = sections(text)
    tables = doc_tables.tables(text)
    assert tables
    for table in tables:
        if 'command' in table.header:
            for row in table.rows:
                assert bench_scripts(row['command']), ('no bench script', row)
        else:
            named = bench_scripts(by_section[table.section])
            assert len(named) == 1, (table.section, 'names no one bench script', named)
    for title, body in by_section.items():
        own = bench_scripts(body)
        for paragraph in re.split(r'\n\s*\n', body):
            if paragraph.lstrip().startswith(('|', '#')) or not _FIGURE.search(paragraph):
                continue
            assert bench_scripts(paragraph) or len(own) == 1, \
                ('a figure without its bench', title, paragraph[:300])


@pytest.mark.parametrize('doc', DOCS, ids=lambda d: d.name)
def test_every_table_of_figures_names_its_bench(doc):
    for table in doc_tables.tables(doc.read_text()):
        if any('figure' in h.lower() for h in table.header):
            for row in table.rows:
                assert bench_scripts(' '.join(row.values())), (doc.name, 'no bench', row)


# -- docs/bags.md: the sample bag -----------------------------------------------------------------

def test_the_sample_bag_is_as_bags_md_says():
    """Size, JointState count, largest gap and overruns of bags/sample as docs/bags.md states."""
    pytest.importorskip('rclpy.serialization')
    from crane_absorber import bags
    sample = REPO / 'bags' / 'sample'
    text = ' '.join((REPO / 'docs' / 'bags.md').read_text().split())
    size = re.search(r'`bags/sample/` \(about ([\d.]+) MB\)', text)
    counts = re.search(r'`joint_states` every 10 ms: (\d+) messages in (\d+) s, (\d+) overruns in '
                       r'its diagnostics, largest gap (\d+) ms', text)
    assert size and counts, 'the sample bag paragraph of docs/bags.md changed its wording'
    total = sum(p.stat().st_size for p in sample.iterdir())
    assert f'{total / 1e6:.1f}' == size.group(1), total
    with bags.open_bag(sample, require_metadata=True) as reader:
        times = [m.log_time_ns for m in reader.messages(['/joint_states'], raw=True)]
        overruns = [int(v.value) for m in reader.messages(['/diagnostics'])
                    for s in m.message.status for v in s.values if v.key == 'overruns']
    assert len(times) == int(counts.group(1))
    assert round((times[-1] - times[0]) * 1e-9) == int(counts.group(2))
    assert overruns and overruns[-1] == int(counts.group(3))     # a count since the start
    gap = max(b - a for a, b in zip(times, times[1:])) * 1e-6
    assert round(gap) == int(counts.group(4)), gap
