"""The one error tree and the one set of validators (crane_absorber.errors)."""

import importlib
import inspect
import math
import pkgutil

import crane_absorber
from crane_absorber import errors
import pytest


def package_modules():
    """Every ROS-free module of the package (the ROS glue is checked where rclpy exists)."""
    names = []
    for info in pkgutil.walk_packages(crane_absorber.__path__, 'crane_absorber.'):
        names.append(info.name)
    return names


def test_every_exception_class_of_the_package_is_under_the_base():
    offenders = []
    for name in package_modules():
        try:
            module = importlib.import_module(name)
        except ImportError:          # rclpy or matplotlib missing: nothing to check here
            continue
        for attr, value in vars(module).items():
            if (inspect.isclass(value) and issubclass(value, BaseException)
                    and value.__module__.startswith('crane_absorber')
                    and not issubclass(value, errors.CraneAbsorberError)
                    and not attr.startswith('_')):
                offenders.append(f'{name}.{attr}')
    assert not offenders, offenders


def test_errors_keep_their_builtin_bases_for_old_callers():
    assert issubclass(errors.ParameterError, ValueError)
    assert issubclass(errors.DivergenceError, RuntimeError)
    assert issubclass(errors.UnfinishedBagError, errors.CorruptBagError)
    assert issubclass(errors.RecorderError, errors.BagError)


def test_parameter_error_names_value_and_allowed():
    exc = errors.ParameterError('payload.mass', -5.0, 'a finite number > 0')
    assert str(exc) == 'payload.mass = -5.0 is not allowed: expected a finite number > 0'
    assert (exc.name, exc.value, exc.allowed) == ('payload.mass', -5.0, 'a finite number > 0')


def test_echo_of_a_huge_value_is_bounded():
    huge = 'x' * 1_000_000
    exc = errors.ParameterError('tuning.mode', huge, 'one of a, b')
    assert len(str(exc)) < 200
    assert exc.value is huge                      # the value itself is kept whole
    # Cut within the bound, the closing quote kept, the true length given.
    assert errors.shown(huge).endswith("...' (1000000 characters)")
    assert len(errors.shown(huge)) == errors.ECHO_LIMIT
    assert errors.shown('short') == "'short'"
    assert errors.shown('x' * 78) == repr('x' * 78)              # 80 with its quotes: whole
    assert errors.cut('y' * 1000) == 'y' * 59 + '... (1000 characters)'
    assert errors.cut('y' * 80) == 'y' * 80 and errors.cut('abcdefgh', 5) == 'ab...'
    assert errors.shown([0.5] * 1000).endswith('... (5000 characters)')  # its repr's length
    name = errors.ParameterError('n' * 100_000, 1.0, 'a known setting')
    assert len(str(name)) < 200 and '(100000 characters) = 1.0' in str(name)


@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf, 'abc', None, [1.0], True])
def test_check_finite_refuses(value):
    with pytest.raises(errors.ParameterError):
        errors.check_finite('x', value)


def test_validators_accept_and_refuse_at_their_bounds():
    assert errors.check_positive('x', '2.5') == 2.5
    with pytest.raises(errors.ParameterError, match='> 0'):
        errors.check_positive('x', 0.0)
    assert errors.check_non_negative('x', 0) == 0.0
    with pytest.raises(errors.ParameterError, match='>= 0'):
        errors.check_non_negative('x', -1e-300)
    assert errors.check_range('x', 1.0, 0.0, 1.0) == 1.0
    with pytest.raises(errors.ParameterError, match=r'\(0.0, 1.0\)'):
        errors.check_range('x', 1.0, 0.0, 1.0, low_open=True, high_open=True)
    assert errors.check_choice('kind', 'a', ('a', 'b')) == 'a'
    with pytest.raises(errors.ParameterError, match="one of 'a', 'b'"):
        errors.check_choice('kind', ['unhashable'], ('a', 'b'))
    assert errors.check_positive_int('n', 3) == 3
    for bad in (0, 2.5, True, 'x'):
        with pytest.raises(errors.ParameterError):
            errors.check_positive_int('n', bad)


def test_one_band_rule():
    assert errors.check_band('band', (0.5, 2.0)) == (0.5, 2.0)
    for bad in ((2.0, 2.0), (2.0, 1.0), (0.0, 1.0), (1.0,), 'ab', (math.nan, 1.0)):
        with pytest.raises(errors.ParameterError):
            errors.check_band('band', bad)
    assert errors.check_band('offsets', (-1.0, 1.0), positive=False) == (-1.0, 1.0)


def test_every_error_survives_pickling_into_and_out_of_a_worker_process():
    """Retunes and studies raise in worker processes: the parent must get the same error."""
    import pickle
    made = [errors.ParameterError('payload.mass', -5.0, '> 0 kg'),
            errors.TuningError('mass_ratio', 2.0, 'must be below 1'),
            errors.DivergenceError(1.5, (0.1, float('nan')), 'state not finite'),
            errors.BagWriteError('disk full', errno=28), errors.ModelError('plain')]
    for exc in made:
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is type(exc) and str(back) == str(exc)
        assert vars(back) == vars(exc) or isinstance(exc, errors.DivergenceError)
    assert pickle.loads(pickle.dumps(made[2])).state[0] == 0.1
    assert pickle.loads(pickle.dumps(made[3])).errno == 28
