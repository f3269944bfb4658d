"""
The command ``python -m crane_absorber.reproduce``: regenerate the reports, figures, numbers.

One command rebuilds everything from the code (no number is typed in by hand)::

    .venv/bin/python -m crane_absorber.reproduce --out docs            # full, a few minutes
    .venv/bin/python -m crane_absorber.reproduce --out /tmp/r --quick  # tiny grids, seconds

With ``--workers N`` (a local Dask cluster) or ``--scheduler tcp://HOST:PORT`` (or
$DASK_SCHEDULER_ADDRESS) the maps, sweeps, Monte Carlo runs and the design chart run their
chunks there (:mod:`crane_absorber.execution`); every number is the same.

It writes

- ``<out>/paper_reproduction.md``: the analogues of the paper's Figs 3, 4, 5, 6, 8, 10, 11, 12
  and 13 (what the paper shows, ours, the parameters stated and assumed, a verdict) and the
  table of every number the paper states next to ours, each with a verdict;
- ``<out>/beyond_the_paper.md``: relative against absolute absorber damping, the response to
  a wind-gust and a sea-state spectrum (Monte Carlo on the batch integrator against the
  linear spectral prediction) and a design chart, frozen against retuned;
- ``<out>/figures/*.png`` and ``<out>/reproduction_numbers.json`` (the table and the key
  results as data).

Each section is timed; the total is printed and written into the reports. Inside a section
each study that runs in chunks draws a progress bar with the time left on stderr (on a
terminal, or always with ``--progress``). The computation is
in the studies (:mod:`~crane_absorber.studies.maps`, :mod:`~crane_absorber.studies.continuation`,
:mod:`~crane_absorber.studies.descent`, :mod:`~crane_absorber.studies.broadband`,
:mod:`~crane_absorber.studies.design`) and :mod:`~crane_absorber.tuning`; the report chooses
the parameters and collects the numbers (:mod:`~crane_absorber.report.paper`,
:mod:`~crane_absorber.report.beyond`), writes the text and the JSON
(:mod:`~crane_absorber.report.markdown`, :mod:`~crane_absorber.report.reproduction_numbers`),
and :mod:`crane_absorber.plotting.report` draws.
"""

import argparse
import dataclasses
from pathlib import Path
import sys
import time

from crane_absorber import execution
from crane_absorber.errors import ParameterError, shown, StudyError
from crane_absorber.progress import ProgressBar
from crane_absorber.report import beyond, beyond_spatial, markdown, paper, reproduction_numbers
from crane_absorber.report.settings import QUICK, SECTIONS, Settings

INTERRUPTED = 130
"""Exit status after Ctrl-C (the chunks on a cluster cancelled, the cluster stopped)."""

BUILDERS = dict(paper.BUILDERS, conventions=beyond.conventions,
                broadband=beyond.broadband_section, design=beyond.design_section,
                directional=beyond_spatial.directional_section,
                whirling=beyond_spatial.whirling_section)
"""Every section of :data:`SECTIONS` and its function ``(settings, figures) -> Section``."""


class SectionProgress:
    """
    The progress of the studies inside the sections: a bar per study run in chunks.

    :meth:`watch` makes an executor's ``results`` draw ``[5/16] fig08 map 2 [###...] 3/8
    4.1 s, 7 s left`` while a study runs: the section among the sections, the study's own
    label and its number in the section, its chunks done (drawn at the start too; a study
    in one chunk, as small ones are in this process, shows 0/1 until it ends).
    """

    def __init__(self, stream=None, enabled=None):
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.section = ''
        self.studies = 0

    def start(self, name, index, count):
        """Say that section ``name``, number ``index`` of ``count`` (from 1), begins."""
        self.section = f'[{index}/{count}] {name}'
        self.studies = 0

    def watch(self, runner):
        """Wrap ``runner.results`` (in place) to draw the bar of each study; return it."""
        inner = runner.results

        def results(function, chunks, label, **options):
            self.studies += 1
            bar = ProgressBar(f'{self.section} {label} {self.studies}'.strip(),
                              stream=self.stream, enabled=self.enabled)
            total, done = len(chunks), 0
            bar(done, total)
            try:
                for item in inner(function, chunks, label, **options):
                    done += 1
                    bar(done, total)
                    yield item
            finally:
                bar.close()
        runner.results = results
        return runner


def build(out, settings=Settings(), sections=SECTIONS, stream=sys.stdout, progress=None):
    """
    Compute every section, draw the figures and write the reports into ``out``.

    ``progress``: a :class:`SectionProgress` told which section runs (its executor watched).

    Returns
    -------
    dict
        'sections' (list of Section), 'total' (s), 'files' (paths written).

    """
    out = Path(out)
    figures = out / 'figures'
    figures.mkdir(parents=True, exist_ok=True)
    done = []
    begin = time.perf_counter()
    for index, name in enumerate(sections, start=1):
        start = time.perf_counter()
        if progress is not None:
            progress.start(name, index, len(sections))
        sec = BUILDERS[name](settings, figures)
        sec.seconds = time.perf_counter() - start
        done.append(sec)
        print(f'{name:12s} {sec.seconds:7.1f} s', file=stream, flush=True)
    total = time.perf_counter() - begin
    files = [markdown.write_paper_report(out, done, total, settings),
             markdown.write_beyond_report(out, done, total, settings),
             reproduction_numbers.write_numbers(out, done, total, settings)]
    files += [p for s in done for p in s.figures]
    print(f'{"total":12s} {total:7.1f} s', file=stream, flush=True)
    return {'sections': done, 'total': total, 'files': files}


def command(out, quick=False, sections=None, stream=None, workers=None, scheduler=None,
            progress=False):
    """
    Check the inputs, build the reports; 0 on success, 1 on bad input (ERROR: printed).

    ``progress``: draw the studies' progress bars on stderr even when it is not a terminal.
    """
    stream = sys.stdout if stream is None else stream

    chosen = list(SECTIONS) if not sections else list(sections)
    unknown = [s for s in chosen if s not in SECTIONS]
    if unknown:
        print(f'ERROR: unknown section(s) {", ".join(map(shown, unknown))}: expected some of '
              f'{", ".join(SECTIONS)}', file=sys.stderr)
        return 1
    out = Path(out)
    if out.exists() and not out.is_dir():
        print(f'ERROR: --out {out} exists and is not a directory', file=sys.stderr)
        return 1
    settings = QUICK if quick else Settings()
    try:
        with execution.opened(workers, scheduler, err=sys.stderr) as runner:
            print(f'studies run {runner.describe()}', file=stream, flush=True)
            bars = SectionProgress(enabled=True if progress else None)
            build(out, dataclasses.replace(settings, executor=bars.watch(runner)), chosen,
                  stream, bars)
    except (ParameterError, StudyError) as exc:
        print(f'ERROR: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print('interrupted: the chunks not yet done were cancelled', file=sys.stderr)
        return INTERRUPTED
    return 0


def main(argv=None):
    """Parse the command line and run :func:`command`; return its exit status."""
    parser = argparse.ArgumentParser(
        prog='python -m crane_absorber.reproduce',
        description='Regenerate docs/paper_reproduction.md, docs/beyond_the_paper.md, their '
        'figures and numbers.', epilog=execution.CLUSTER_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--out', default='docs', help='output directory (default: docs)')
    parser.add_argument('--quick', action='store_true',
                        help='tiny grids: every file in seconds, numbers coarse (for tests)')
    parser.add_argument('--sections', nargs='+', metavar='NAME',
                        help='only these sections (' + ', '.join(SECTIONS) + ')')
    parser.add_argument('--workers', type=int, metavar='N',
                        help='run the studies on a local Dask cluster of N worker processes')
    parser.add_argument('--scheduler', metavar='ADDRESS',
                        help='run the studies on an existing Dask cluster, tcp://HOST:PORT '
                             f'(default ${execution.SCHEDULER_VARIABLE} when set)')
    parser.add_argument('--progress', action='store_true',
                        help="draw the studies' progress bars on stderr even when it is not a "
                             'terminal')
    args = parser.parse_args(argv)
    return command(args.out, args.quick, args.sections, workers=args.workers,
                   scheduler=args.scheduler, progress=args.progress)


if __name__ == '__main__':
    sys.exit(main())
