"""
The argparse pieces every command shares: its parser, its help as plain text, number options.

Every command's parser is :func:`parser`: its ``prog`` the name of the executable (what
``ros2 run crane_absorber <name>`` and ``<name> --help`` show), its description and epilog
taken from the module docstring and turned into plain text (:func:`plain`: no reST roles, no
double back quotes, no ``::``).

A number option's argparse type is :func:`number` of one of the validators of
:mod:`crane_absorber.errors`, so that every value outside an option's range gets the same
sentence, whatever is wrong with it (negative, zero, not a number, not finite)::

    replay: error: argument --rate: '-1' is not allowed: expected a finite number > 0 (bag
    seconds per wall-clock second)

and a value refused later, by the command itself, reads the same (:func:`problem`).
"""

import argparse
import re

from crane_absorber.errors import ParameterError, shown

_ROLE = re.compile(r':(?:func|mod|class|data|meth|attr|obj|exc|py:\w+):`~?([^`]+)`')
_LITERAL = re.compile(r'``([^`]+)``')
_STRONG = re.compile(r'\*\*([^*]+)\*\*')
_LITERAL_BLOCK = re.compile(r'(\S)::$', re.MULTILINE)
_ALONE_BLOCK = re.compile(r'^(\s*)::$', re.MULTILINE)


def plain(text):
    """
    Return reST ``text`` as the plain text a terminal shows.

    Roles (``:func:`x```) become their target's name, double back quotes their content,
    ``**bold**`` its words; a paragraph's closing ``::`` (a literal block follows) becomes
    ``:``. Indented blocks and line breaks stay as they are.
    """
    text = _ROLE.sub(r'\1', text)
    text = _LITERAL.sub(r'\1', text)
    text = _STRONG.sub(r'\1', text)
    text = _LITERAL_BLOCK.sub(r'\1:', text)
    return _ALONE_BLOCK.sub('', text)


def parser(prog, doc, epilog=None):
    """
    Return the argparse parser of the command ``prog``.

    ``doc``: the module docstring; its first paragraph is the description. ``epilog``: the
    text after the options (default: the docstring's other paragraphs). Both in plain text,
    line breaks kept.
    """
    paragraphs = doc.strip().split('\n\n', 1)
    if epilog is None:
        epilog = paragraphs[1] if len(paragraphs) > 1 else None
    return argparse.ArgumentParser(
        prog=prog, description=plain(paragraphs[0]),
        epilog=plain(epilog) if epilog else None,
        formatter_class=argparse.RawDescriptionHelpFormatter)


def number(check, *bounds, note='', allowed=None):
    """
    Return the argparse type of a number option checked by ``check`` (an errors validator).

    ``check(name, value, *bounds)`` is one of :func:`crane_absorber.errors.check_finite`,
    ``check_positive``, ``check_non_negative``, ``check_range``, ``check_positive_int``.
    ``note`` (e.g. ``'s'``) follows the allowed range in the message, in parentheses;
    ``allowed`` replaces the validator's own words for it (one sentence for every refusal).
    """
    def convert(text):
        try:
            return check('value', text, *bounds)
        except (ParameterError, ValueError, OverflowError) as exc:
            words = allowed or getattr(exc, 'allowed', None) or 'a number'
            raise argparse.ArgumentTypeError(refusal(text, words, note)) from None
    convert.__name__ = getattr(check, '__name__', 'number').replace('check_', '')
    return convert


def refusal(value, allowed, note=''):
    """Return the one sentence of a refused option value: ``'x' is not allowed: expected ...``."""
    return f'{shown(value)} is not allowed: expected {allowed}' + (f' ({note})' if note else '')


def problem(option, value, check, *bounds, note='', allowed=None):
    """
    Return the refusal of an option given in a call rather than on the command line, or None.

    The same sentence as the argparse type of :func:`number`, after the option's name:
    ``--rate: -1.0 is not allowed: expected a finite number > 0 (...)``.
    """
    if value is None:
        return None
    try:
        check(option, value, *bounds)
    except ParameterError as exc:
        return f'{option}: {refusal(value, allowed or exc.allowed, note)}'
    return None
