"""
Bags that come with the package, found by name: ``replay sample``, ``analyze sample``.

A bag argument that is an existing path is that path. One that is not, and is a bare name (no
``/``), is looked up as ``bags/<name>`` in the package's share folders, in this order:

1. the share folder ``ros2 run`` would use (ament_index_python, on ``AMENT_PREFIX_PATH``):
   ``<prefix>/share/crane_absorber/bags``;
2. the share folder of the running interpreter's prefix (a venv install whose prefix is not on
   ``AMENT_PREFIX_PATH``): ``<sys.prefix>/share/crane_absorber/bags``;
3. the ``bags`` folder of the source tree, when the package runs from a checkout.

A name found nowhere is one ``ERROR:`` line that names every folder looked in.
"""

import os
from pathlib import Path
import sys

from crane_absorber.errors import BagNotFoundError, cut

PACKAGE = 'crane_absorber'
BAGS = 'bags'
"""The folder of the package's bags, in its share folder and in the source tree."""


def bag_folders():
    """Return the folders a bag name is looked up in, in order, without repeats."""
    folders = []
    try:
        from ament_index_python.packages import get_package_share_directory
        folders.append(Path(get_package_share_directory(PACKAGE)) / BAGS)
    except (ImportError, LookupError, ValueError, OSError):
        pass    # not installed where ament looks (PackageNotFoundError is a KeyError)
    folders.append(Path(sys.prefix) / 'share' / PACKAGE / BAGS)
    source = Path(__file__).resolve().parents[2]
    if (source / 'package.xml').is_file() and (source / PACKAGE).is_dir():
        folders.append(source / BAGS)
    unique = []
    for folder in folders:
        if folder not in unique:
            unique.append(folder)
    return unique


def is_name(text):
    """Return whether ``text`` is a bare bag name (no folder part, not '.' or '..')."""
    text = str(text)
    return (bool(text) and text not in ('.', '..') and '\x00' not in text
            and os.sep not in text and (os.altsep is None or os.altsep not in text))


def find_bag(text):
    """
    Return the path of the bag ``text``: the path itself, or the package's bag of that name.

    Raises
    ------
    BagNotFoundError
        ``text`` is a bare name that is neither a path nor a bag of the package; the message
        names the folders looked in. A missing path with a folder part is returned as it is,
        for the caller's own message.

    """
    path = Path(text)
    try:
        exists = path.exists()
    except (OSError, ValueError):   # a NUL, a name too long
        exists = False
    if exists or not is_name(text):
        return path
    folders = bag_folders()
    for folder in folders:
        if (folder / path).exists():
            return folder / path
    raise BagNotFoundError(
        f'no bag at {cut(repr(str(text)), 120)}: not a path here, and no bag of that name in '
        + ', '.join(str(folder) for folder in folders))


BAG_HELP = ('bag directory or .mcap file, or the name of a bag installed with the package '
            '(sample)')
"""The ``--help`` text of the bag argument of replay and analyze."""
