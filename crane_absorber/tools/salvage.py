"""
Repair recordings that were killed before they were closed, and damaged finished files.

A crashed or killed recorder leaves an MCAP file without its summary and footer and no
``metadata.yaml``; ``ros2 bag play`` and most viewers refuse it.  This tool keeps the damaged
file as ``<file>.mcap.corrupt`` and writes a finished MCAP with every message of its complete
chunks under the original name, plus ``metadata.yaml``.  A finished file is checked chunk by
chunk (decompression and CRC); one with damaged chunks is rewritten the same way with the
messages of its readable chunks, the line naming each chunk skipped.  Bags whose chunks all
read are left alone; a finished MCAP that only lacks ``metadata.yaml`` gets one.  The exit
status is 0 when every bag is readable afterwards (recovered bags included), else 1.  A
recording whose process is still alive (it holds the bag's lock file ``<file>.mcap.lock``) is
refused with an ERROR naming that process, and nothing is changed.

Usage::

    python3 -m crane_absorber.tools.salvage bags/crane_absorber_20260101_120000 [...]
"""

import sys

from crane_absorber.bags import BagError, salvage
from crane_absorber.tools import _args, _exits


def command(paths, keep_original=True, out=None, err=None):
    """Salvage each path; print one line per bag; return 0 if all succeeded, else 1."""
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    if not paths:
        print('ERROR: give at least one bag directory or .mcap file', file=err)
        return 1
    status = 0
    for path in paths:
        try:
            report = salvage(path, keep_original=keep_original)
        except BagError as exc:
            print(_exits.one_line(f'ERROR: {exc}'), file=err)
            status = 1
            continue
        counts = ', '.join(f'{topic} {n}' for topic, n in sorted(report.topics.items()))
        if report.action == 'rewritten':
            kept = (f'; damaged original kept as {report.original_path}'
                    if report.original_path else '')
            print(f'{report.mcap_path}: recovered {report.messages} messages from '
                  f'{report.chunks} complete chunks ({report.skipped_chunks} damaged chunks '
                  f'skipped; {report.note}){kept}', file=out)
        elif report.action == 'recovered':
            kept = (f'; damaged original kept as {report.original_path}'
                    if report.original_path else '')
            print(f'{report.mcap_path}: damaged; recovered {report.messages} messages from '
                  f'{report.chunks} readable chunks ({report.note}){kept}', file=out)
        else:
            print(f'{report.mcap_path}: {report.action} ({report.note}), '
                  f'{report.messages} messages', file=out)
        if counts:
            print(f'  {counts}', file=out)
    return status


@_exits.guarded
def main(argv=None):
    """Entry point: ``salvage [--delete-original] PATH [PATH ...]``."""
    parser = _args.parser('salvage', __doc__, epilog='')
    parser.add_argument('paths', nargs='+', metavar='PATH',
                        help='bag directory or .mcap file')
    parser.add_argument('--delete-original', action='store_true',
                        help='delete the damaged file after a successful repair')
    args = parser.parse_args(argv)
    return command(args.paths, keep_original=not args.delete_original)


if __name__ == '__main__':
    sys.exit(main())
