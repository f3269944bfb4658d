"""
Write the robot description (URDF) of a configured crane.

Usage::

    description                                   # config/default.yaml, to stdout
    description --config spatial -o crane.urdf    # or --output / --out

The URDF is the one the node publishes on ``robot_description`` for the same config
(crane_absorber/live/description.py: joints, links, frames). ``--config`` takes a name or a
path as ``sim --config`` does.
"""

import sys

from crane_absorber.live import description
from crane_absorber.tools import _args, _exits
from crane_absorber.tools import sim


def command(config, out_path=None, out=None):
    """Write the URDF of ``config`` to ``out_path`` (``out``, stdout, when None); return 0."""
    settings = sim.load_config(sim.find_config(config))
    settings.pop('use_sim_time', None)          # rclpy's, not the crane's (a param dump has it)
    text = description.urdf(settings)
    if out_path is None:
        (sys.stdout if out is None else out).write(text)
    else:
        with open(out_path, 'w', encoding='utf-8') as stream:
            stream.write(text)
    return 0


@_exits.guarded
def main(argv=None):
    """Entry point: ``description [--config NAME|PATH] [-o|--output FILE]``."""
    parser = _args.parser('description', __doc__, epilog='')
    parser.add_argument('--config', default=sim.DEFAULT_CONFIG, metavar='NAME|PATH',
                        help='config/NAME.yaml of the package, or a parameters file '
                             '(default: %(default)s)')
    parser.add_argument('-o', '--output', '--out', dest='out', metavar='FILE',
                        help='write the URDF here (default: stdout)')
    args = parser.parse_args(argv)
    return command(args.config, args.out)


if __name__ == '__main__':
    sys.exit(main())
