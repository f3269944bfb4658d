"""
The spatial live steppers' compiled step (crane_absorber.spatial.kernels) as the live loop runs it.

The step is the model's functions written out as one function: it must give the Python step's
states bit for bit while the parameters change at every sub-step (a moving hoist, moving
absorber masses), call no model function, refuse what it cannot write out, turn a zero
divisor into the divergence the Python path reports, and pack the parameters once per change.
"""

import ast
import random

from crane_absorber import kernels
from crane_absorber.errors import DivergenceError
from crane_absorber.live.settings import build_crane, complete_settings
from crane_absorber.spatial import integrate, model as spatial_model, pendulum
from crane_absorber.spatial import kernels as spatial_kernels
import pytest

needs_numba = pytest.mark.skipif(not kernels.available(), reason='numba is not installed')

KINDS = [('none', False), ('cable', False), ('below', False), ('tri_pendulum', False),
         ('tri_pendulum', True)]
MODEL_CALLS = ('system', 'solve_symmetric', 'accelerations_components', 'body2_state',
               'rk4_floats', 'payload_accelerations', 'payload_rk4_floats')


def params_of(kind, second_unit, direction, rng):
    crane, force = build_crane(complete_settings({'absorber.kind': kind,
                                                  'force.direction': direction}))
    return spatial_model.make_params(
        crane, force, heading=rng.uniform(-1.0, 1.0) if kind == 'tri_pendulum' else 0.0,
        second_unit=second_unit, force_heading=rng.uniform(-3.0, 3.0),
        ext_force=tuple(rng.uniform(-200.0, 200.0) for _ in range(3)),
        suspension_accel=tuple(rng.uniform(-0.3, 0.3) for _ in range(3)),
        length=rng.uniform(12.0, 25.0), t_ref=0.0)


def moving(p, rng):
    return p._replace(moving=1.0, first_moment_rate=rng.uniform(-0.02, 0.02) * p.first_moment,
                      inertia_rate=rng.uniform(-0.02, 0.02) * p.inertia,
                      second_moment_rate=rng.uniform(-0.02, 0.02) * p.second_moment,
                      second_inertia_rate=rng.uniform(-0.02, 0.02) * p.second_inertia)


@needs_numba
@pytest.mark.parametrize('masses', ['still', 'moving'])
@pytest.mark.parametrize('direction', ['horizontal', 'follower'])
@pytest.mark.parametrize('kind, second_unit', KINDS)
def test_the_compiled_step_is_the_python_step_bit_for_bit(kind, second_unit, direction,
                                                          masses):
    rng = random.Random(f'{kind} {second_unit} {direction} {masses}')
    p = params_of(kind, second_unit, direction, rng)
    if masses == 'moving':
        p = moving(p, rng)
    x0 = (0.3, -0.2, 0.4, 0.1, 0.1, -0.1, 0.2, -0.3)
    for make in (integrate.Stepper, pendulum.PendulumStepper):
        fast, slow = make(p, x0, 0.005, compiled=True), make(p, x0, 0.005, compiled=False)
        for k in range(300):
            # The hoist moving: new parameters (a new object) at every sub-step.
            length = p.length + 0.002 * k
            fast.params = slow.params = p._replace(length=length, length_rate=0.4,
                                                   length_accel=0.1, t_ref=slow.t)
            fast.step_once()
            slow.step_once()
            assert fast.state == slow.state, (make.__name__, k)
        assert max(abs(v) for v in slow.state[:2]) > 0.01          # it swung


def test_the_written_out_step_calls_no_model_function():
    for source, name in ((spatial_kernels.crane_source(), 'rk4_floats'),
                         (spatial_kernels.pendulum_source(), 'payload_rk4_floats')):
        advance = [f for f in ast.parse(source).body
                   if isinstance(f, ast.FunctionDef) and f.name == 'advance']
        assert len(advance) == 1
        called = {n.func.id for stmt in advance[0].body for n in ast.walk(stmt)
                  if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
        assert called == {'range', 'isfinite', 'fabs', 'sin', 'cos'}, called
        assert f'# new = {name}(t, x, h, p), written out:' in source
        assert f'def {name}(' in source                          # what it is written from


def test_what_cannot_be_written_out_is_refused():
    defs = {f.name: f for f in ast.parse(
        'def g(x):\n    return x * 2.0\n'
        'def twice(x):\n    if x:\n        return 1.0\n    return 2.0\n'
        'def top(x):\n    y = g(x) + 1.0\n    return y\n'
        'def top2(x):\n    y = twice(x)\n    return y\n'
        'def top3(x):\n    y = g(x=x)\n    return y\n').body}
    with pytest.raises(TypeError, match='in an expression'):
        spatial_kernels._written_out(defs['top'], defs)
    with pytest.raises(TypeError, match='one return, at the end'):
        spatial_kernels._written_out(defs['top2'], defs)
    with pytest.raises(TypeError, match='positional arguments only'):
        spatial_kernels._written_out(defs['top3'], defs)


def test_tuple_assignments_are_split_only_where_that_means_the_same():
    body = ast.parse('a, b = (1.0, 2.0)\na, b = (b, a)\nc, d = (a, b + a)\n').body
    text = [ast.unparse(s) for s in spatial_kernels._one_by_one(body)]
    assert text == ['a = 1.0', 'b = 2.0', 'a, b = (b, a)', 'c = a', 'd = b + a']
    split, kept = {}, {}
    exec('\n'.join(text), split)
    exec('a, b = (1.0, 2.0)\na, b = (b, a)\nc, d = (a, b + a)\n', kept)
    assert [split[n] for n in 'abcd'] == [kept[n] for n in 'abcd'] == [2.0, 1.0, 2.0, 3.0]


@needs_numba
@pytest.mark.parametrize('make', [integrate.Stepper, pendulum.PendulumStepper])
def test_a_zero_divisor_is_a_divergence_in_both_paths(make):
    p = params_of('below', False, 'horizontal', random.Random(1))._replace(hub_mass=0.0)
    for compiled in (True, False):
        stepper = make(p, (0.1,) + (0.0,) * 7, 0.005, compiled=compiled)
        with pytest.raises(DivergenceError):
            stepper.step_once()
        assert stepper.steps == 0 and stepper.state == (0.1,) + (0.0,) * 7


@needs_numba
def test_the_parameters_are_packed_once_per_change():
    p = params_of('tri_pendulum', True, 'follower', random.Random(2))
    stepper = integrate.Stepper(p, (0.1,) + (0.0,) * 7, 0.005, compiled=True)
    packed = []
    pack_into = stepper._pack_into

    def counting(*args):
        packed.append(args[2:])
        pack_into(*args)

    stepper._pack_into = counting
    for _ in range(10):
        stepper.step_once()
    stepper.advance(0.05)
    assert len(packed) == 1
    stepper.params = p._replace(length=p.length + 1.0)
    stepper.step_once()
    stepper.step_once()
    assert len(packed) == 2 and packed[1] == tuple(stepper.params)
    assert list(stepper._fields) == [float(v) for v in stepper.params]


def test_a_name_assigned_again_gets_a_new_name_and_every_later_read_follows():
    source = ('a = 1.0\nb = a + 1.0\na = b * 2.0\nc = a + b\nif c:\n    d = a\nelse:\n'
              '    d = b\nd = d + a\n')
    body = spatial_kernels._versioned(ast.parse(source).body, set())
    text = '\n'.join(ast.unparse(s) for s in body)
    assert text == ('a = 1.0\nb = a + 1.0\na_2 = b * 2.0\nc = a_2 + b\nif c:\n    d = a_2\n'
                    'else:\n    d = b\nd = d + a_2')             # d, set in a branch, kept
    renamed, plain = {}, {}
    exec(text, renamed)
    exec(source, plain)
    assert renamed['d'] == plain['d'] == 8.0
