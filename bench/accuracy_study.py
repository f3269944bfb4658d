"""
Accuracy of the fixed-step RK4 against the DOP853 reference; writes the accuracy report.

For each system (the paper's Case III at n = 0.9, 1, 1.1, Case II, Case I, the baseline, a
stiff short-absorber Case II and a realistic 5 t crane with a tri-pendulum) the live
:class:`~crane_absorber.integrate.Stepper` is run at several steps over ``--duration``
seconds and compared with :func:`~crane_absorber.integrate.integrate_reference` (DOP853,
rtol 1e-11) every 0.1 s. A cheaper scheme (a one-evaluation leapfrog at a quarter of the
step, the same work as RK4) is compared on two systems, and the step of
:func:`~crane_absorber.studies.steady.steady_amplitudes` on the paper's Case III.

Run::

    PYTHONPATH=. python3 bench/accuracy_study.py            # writes docs/integration_accuracy.md
    PYTHONPATH=. python3 bench/accuracy_study.py --quick --output -   # smaller, to stdout
"""

import argparse
import math
import os
import sys
import time

from crane_absorber import dynamics, integrate, kernels, model
from crane_absorber.studies import steady
import numpy as np

STEPS = (0.05, 0.02, 0.01, 0.005, 0.002, 0.001)
SAMPLE = 0.1            # s between comparisons (a multiple of every step above)
REFERENCE_RTOL = 1e-11
REFERENCE_ATOL = 1e-13
MEASURE_PERIODS = 3     # amplitude: max |payload angle| over the last periods of the run
SELECTION_TOLERANCE = 1e-6   # rad: the live step must keep every system's max error below


def _tuned_gamma(mu, eta, fallback=1.39):
    try:
        from crane_absorber import tuning
        return tuning.gamma_roots('corrected', mu, eta)[0], 'corrected Den Hartog'
    except Exception:  # the tuning module is optional here: fall back to the paper's value
        return fallback, 'fixed'


def realistic_crane():
    """
    Return a 5 t payload in its cage on 20 m of cable, tri-pendulum of 3 x 100 kg, h2 = 1.5 m.

    Relative (hub bearing) damping from Den Hartog's rule, light air damping on the cable
    swing (d1 = 0.02), a horizontal wind force of 0.1 % of the weight at the swing frequency.
    """
    payload_mass, arm_mass, cable, h2 = 5000.0, 100.0, 20.0, 1.5
    total = payload_mass + 3.0 * arm_mass
    mu, eta = arm_mass / total, cable / h2
    gamma, _ = _tuned_gamma(mu, eta)
    h1 = gamma * h2
    inertia = arm_mass * (h1 ** 2 + 2.0 * h2 ** 2)
    omega = math.sqrt(model.GRAVITY / cable)
    eps = mu * (gamma - 1.0) ** 2 / (gamma ** 2 + 2.0)
    d2 = math.sqrt(1.5 * eps * (1.0 - eps))
    crane = model.Crane(model.Payload(payload_mass, cable, 0.02 * omega * total * cable ** 2),
                        model.TriPendulum(arm_mass, h1, h2, d2 * omega * inertia, 'relative'))
    force = model.SideForce(0.001 * total * model.GRAVITY, omega, 0.0, 'horizontal')
    return crane, force


def systems(quick=False):
    """(name, description, crane, force) of every studied system."""
    gamma, rule = 1.39, 'paper value'
    out = []
    for n in ((1.0,) if quick else (0.9, 1.0, 1.1)):
        crane, force = model.case3_from_groups(0.05, gamma, 10.0, f1=0.002, n=n, d1=0.05,
                                               d2=0.04, length=20.0)
        out.append((f'Case III, n = {n:g}', f'mu 0.05, gamma {gamma} ({rule}), eta 10, '
                    'f1 0.002, d1 0.05, d2 0.04, l1 20 m', crane, force))
    if quick:
        return out
    crane, force = model.case2_from_groups(0.05, 1.0, lam=0.04, n=1.0, d1=0.05, d2=0.1)
    out.append(('Case II', 'mu 0.05, eta 1, lam 0.04, d1 0.05, d2 0.1, L 20 m, n 1', crane,
                force))
    crane, force = model.case1_from_groups(0.95, 2.0, lam=0.0021, n=1.0, d1=0.05, d2=0.05)
    out.append(('Case I', 'mu 0.95, eta 2, lam 0.0021, d1 0.05, d2 0.05, L 20 m, n 1', crane,
                force))
    crane, force = model.baseline_from_groups(0.05, 0.002, 1.0, cable_length=20.0)
    out.append(('baseline', 'payload alone, d1 0.05, f1 0.002, l 20 m, n 1', crane, force))
    crane, force = model.case2_from_groups(0.05, 20.0, lam=0.04, n=1.0, d1=0.05, d2=0.1)
    out.append(('Case II, L2 = 1 m (stiff)', 'mu 0.05, eta 20, lam 0.04, d1 0.05, d2 0.1, '
                'L 20 m, n 1', crane, force))
    crane, force = model.case1_from_groups(0.95, 2.0, lam=0.0021, n=1.0, d1=0.05, d2=0.05,
                                           length=5.0)
    out.append(('Case I, L = 5 m (hoisted)', 'as Case I with the cable hoisted to L 5 m',
                crane, force))
    crane, force = realistic_crane()
    g = crane.groups()
    out.append(('realistic 5 t crane', f'5000 kg + 3 x 100 kg arms, cable 20 m, h2 1.5 m, '
                f'gamma {g["gamma"]:.4f} ({_tuned_gamma(g["mu"], g["eta"])[1]}), relative '
                f'damping d2 {g["d2"]:.4f}, d1 0.02, wind 0.1 % of weight', crane, force))
    return out


def initial_state(crane):
    """Start displaced (2.9 deg on body 2, 1.1 deg on the cable) so every mode rings."""
    return (0.02, 0.05, 0.0, 0.0) if crane.reduce().has_body2 else (0.02, 0.0, 0.0, 0.0)


def run_stepper(params, x0, step, duration):
    """Stepper states every SAMPLE seconds, and the wall time of the run."""
    stepper = integrate.Stepper(params, x0, step=step)
    out = [stepper.state]
    begin = time.perf_counter()
    for _ in range(int(round(duration / SAMPLE))):
        stepper.advance(SAMPLE)
        out.append(stepper.state)
    return np.array(out), time.perf_counter() - begin


def run_leapfrog(params, x0, step, duration):
    """
    Integrate by kick-drift-kick leapfrog; return the states every SAMPLE seconds.

    One evaluation per step (the end kick's acceleration is evaluated with the half-step
    rate and reused).
    """
    acc = dynamics.accelerations
    th1, th2, w1, w2 = x0
    a1, a2 = acc(0.0, th1, th2, w1, w2, params, math.sin, math.cos)
    per_sample = int(round(SAMPLE / step))
    out = [tuple(x0)]
    k = 0
    for _ in range(int(round(duration / SAMPLE))):
        for _ in range(per_sample):
            h = step
            v1, v2 = w1 + 0.5 * h * a1, w2 + 0.5 * h * a2
            th1, th2 = th1 + h * v1, th2 + h * v2
            k += 1
            a1, a2 = acc(k * h, th1, th2, v1, v2, params, math.sin, math.cos)
            w1, w2 = v1 + 0.5 * h * a1, v2 + 0.5 * h * a2
        out.append((th1, th2, w1, w2))
    return np.array(out)


def errors(states, reference, payload_index, period):
    """Max |angle error| (rad) over both angles and the relative payload amplitude error."""
    max_error = float(np.max(np.abs(states[:, :2] - reference[:, :2])))
    window = int(round(MEASURE_PERIODS * period / SAMPLE))
    amp = np.max(np.abs(states[-window:, payload_index]))
    amp_ref = np.max(np.abs(reference[-window:, payload_index]))
    return max_error, float(abs(amp - amp_ref) / amp_ref)


def study(duration, quick=False, log=print):
    """Run the whole study; return a dict of results for the report."""
    times = np.arange(int(round(duration / SAMPLE)) + 1) * SAMPLE
    steps = (0.05, 0.01, 0.005, 0.001) if quick else STEPS
    rows, leapfrog, cost = [], [], {}
    for name, description, crane, force in systems(quick):
        tb = crane.reduce()
        params = dynamics.make_params(tb, force)
        x0 = initial_state(crane)
        begin = time.perf_counter()
        ref = integrate.integrate_reference(params, x0, times, rtol=REFERENCE_RTOL,
                                            atol=REFERENCE_ATOL)
        ref_cost = time.perf_counter() - begin
        tighter = integrate.integrate_reference(params, x0, times, rtol=REFERENCE_RTOL / 10,
                                                atol=REFERENCE_ATOL / 10)
        floor = float(np.max(np.abs(tighter[:, :2] - ref[:, :2])))
        payload_index = 1 if tb.payload_on_body2 else 0
        period = 2.0 * math.pi / force.frequency
        freqs = _mode_frequencies(crane, force)
        measured = int(round(MEASURE_PERIODS * period / SAMPLE))
        row = {'name': name, 'description': description, 'floor': floor,
               'ref_cost': ref_cost, 'modes': freqs,
               'swing': float(np.max(np.abs(ref[:, :2]))),
               'amplitude': float(np.max(np.abs(ref[-measured:, payload_index]))),
               'errors': {}}
        for step in steps:
            states, wall = run_stepper(params, x0, step, duration)
            row['errors'][step] = errors(states, ref, payload_index, period)
            cost.setdefault(step, []).append((duration / wall, duration / step / wall))
        rows.append(row)
        log(f'{name:28s} floor {floor:.1e}  ' + '  '.join(
            f'{s:g}: {e[0]:.2e}' for s, e in row['errors'].items()))
        if name == 'Case III, n = 1' or 'stiff' in name:
            for step in steps:
                if step not in (0.05, 0.01, 0.005):
                    continue
                states = run_leapfrog(params, x0, step / 4.0, duration)
                leapfrog.append((name, step, errors(states, ref, payload_index, period),
                                 row['errors'][step]))
    step_study = steady_step_study(quick)
    return {'rows': rows, 'leapfrog': leapfrog, 'steady': step_study, 'duration': duration,
            'steps': steps,
            'speed': {s: float(np.median([c[0] for c in v])) for s, v in cost.items()},
            'rate': {s: float(np.median([c[1] for c in v])) for s, v in cost.items()}}


def _mode_frequencies(crane, force):
    from crane_absorber import linear
    return tuple(float(w) for w in linear.linearize_crane(crane, force).modes()[0])


def steady_step_study(quick=False):
    """Relative error of steady_amplitudes vs steps per forcing period (paper's Case III)."""
    crane, force = model.case3_from_groups(0.05, 1.39, 10.0, f1=0.002, n=1.0, d1=0.05,
                                           d2=0.04)
    params = dynamics.make_params(crane.reduce(), force)
    period = 2.0 * math.pi / force.frequency
    settle = 10 if quick else 30
    ref = steady.steady_amplitudes(params, periods_settle=settle, step=period / 640)
    out = []
    for per_period in ((20, 40, 80) if quick else (10, 20, 30, 40, 80, 160)):
        got = steady.steady_amplitudes(params, periods_settle=settle,
                                       step=period / per_period)
        out.append((per_period, float(got.payload / ref.payload - 1.0),
                    float(got.absorber / ref.absorber - 1.0)))
    return {'settle': settle, 'payload': float(ref.payload), 'absorber': float(ref.absorber),
            'rows': out}


def choose_step(result):
    """Largest studied step whose max error is below SELECTION_TOLERANCE for every system."""
    good = [s for s in result['steps']
            if all(r['errors'][s][0] < SELECTION_TOLERANCE for r in result['rows'])]
    return max(good) if good else min(result['steps'])


def _at_floor(error, floor):
    text = f'{error:.1e}'
    return f'({text})' if error < 2.0 * floor else text


def report(result, command):
    """Return the markdown report."""
    chosen = choose_step(result)
    lines = _tables(result, command)
    lines += _step_discussion(result, chosen)
    lines += _steady_section(result)
    return '\n'.join(lines)


def _tables(result, command):
    """Return the report's heading and its tables of errors and cost, as lines."""
    steps, rows = result['steps'], result['rows']
    lines = ['# Integration accuracy of the live stepper', '',
             f'Generated by `{command}` (numpy {np.__version__}). Do not edit by hand.', '',
             'The live loop integrates with the classical fourth-order Runge-Kutta scheme at '
             'a fixed step (`integrate.Stepper`; `integrate_batch` is the same arithmetic '
             'over arrays). Each system below starts displaced (0.02 rad on the cable, '
             '0.05 rad on body 2) under its harmonic side force, so the forced response and '
             'every free mode are present, and is integrated for '
             f'{result["duration"]:g} s. The reference is `integrate_reference` (scipy DOP853, '
             f'rtol {REFERENCE_RTOL:g}, atol {REFERENCE_ATOL:g}); its own error (the '
             'difference to rtol and atol ten times tighter) is the *floor* column. States '
             f'are compared every {SAMPLE:g} s.', '',
             '## Systems', '',
             '| system | parameters | linear modes, rad/s | max swing, rad |',
             '|---|---|---|---|']
    for r in rows:
        modes = ', '.join(f'{w:.3f}' for w in r['modes'])
        lines.append(f'| {r["name"]} | {r["description"]} | {modes} | {r["swing"]:.3f} |')
    lines += ['', '## Max angle error over the run, rad', '',
              'Largest |angle - reference| of either angle (cable and body 2) over the run. '
              'In parentheses: within twice the reference floor, i.e. not resolved (the '
              'true error is smaller).', '',
              '| system | floor | ' + ' | '.join(f'h = {s:g} s' for s in steps) + ' |',
              '|---|---|' + '---|' * len(steps)]
    for r in rows:
        lines.append(f'| {r["name"]} | {r["floor"]:.1e} | ' + ' | '.join(
            _at_floor(r['errors'][s][0], r['floor']) for s in steps) + ' |')
    lines += ['', '## Payload amplitude error', '',
              f'Relative error of max |payload angle| over the last {MEASURE_PERIODS} '
              'forcing periods of the run (same samples for stepper and reference).', '',
              '| system | amplitude, rad | ' + ' | '.join(f'h = {s:g} s' for s in steps)
              + ' |', '|---|---|' + '---|' * len(steps)]
    for r in rows:
        lines.append(f'| {r["name"]} | {r["amplitude"]:.4f} | ' + ' | '.join(
            f'{r["errors"][s][1]:.1e}' for s in steps) + ' |')
    speed = result['speed']
    path = (f'the compiled kernel of `crane_absorber.kernels`, numba {kernels.numba_version()}'
            if kernels.available() else 'the inlined Python RK4 of `crane_absorber.rhs` (no '
            'numba)')
    lines += ['', '## Cost of the live stepper', '',
              'Simulated seconds per wall-clock second of one `Stepper` on this machine '
              f'(median over the systems; one core; {path}; `advance` of 0.1 s per call):', '',
              '| step, s | ' + ' | '.join(f'{s:g}' for s in steps) + ' |',
              '|---|' + '---|' * len(steps),
              '| simulated s / wall s | ' + ' | '.join(f'{speed[s]:.0f}' for s in steps)
              + ' |',
              '| steps / wall s | ' + ' | '.join(f'{result["rate"][s]:.0f}' for s in steps)
              + ' |', '',
              'Every path integrates the same arithmetic: `dynamics.accelerations` is the one '
              'model; `crane_absorber.rhs` generates from its source the right-hand side '
              'specialised to the inputs present (the numpy batch, the inlined Python RK4) and '
              '`crane_absorber.kernels` compiles it with numba (the batch kernel of the '
              'steady-state studies, the live stepper). The compiled stepper and the Python '
              'one agree to 1e-12 (`test/test_kernels.py`), so the errors above hold for both. '
              "The kernel is compiled once per machine (a few seconds, into numba's cache "
              'under `~/.cache/crane_absorber` or `$CRANE_ABSORBER_CACHE`) and loaded from the '
              "cache when a process makes its first `Stepper`, before the live loop's first "
              'tick; `bench/bench_integrate.py` prints both delays.', '']
    return lines


def _step_discussion(result, chosen):
    """Return the report's choice of the live default step, as lines."""
    steps, rows, speed = result['steps'], result['rows'], result['speed']
    default = integrate.DEFAULT_STEP
    lines = []
    worst = max(r['errors'][default][0] for r in rows) if default in steps else math.nan
    worst_amp = max(r['errors'][default][1] for r in rows) if default in steps else math.nan
    stiff = [r for r in rows if 'stiff' in r['name'] or r['name'].split(',')[0] == 'Case I']
    lines += ['## The live default step', '',
              f'`integrate.DEFAULT_STEP` = {default:g} s. At this step the largest angle '
              f'error of any system above over {result["duration"]:g} s is {worst:.1e} rad '
              f'and the largest payload amplitude error {worst_amp:.1e} (relative).', '',
              f"Selection rule: the largest studied step that keeps every system's max "
              f'angle error below {SELECTION_TOLERANCE:g} rad (0.00006 deg, far below any '
              f'swing amplitude of interest) is {chosen:g} s.']
    hoisted = next((r for r in rows if 'hoisted' in r['name']), None)
    if chosen >= default and hoisted is not None:
        e_chosen, e_default = hoisted['errors'][chosen][0], hoisted['errors'][default][0]
        # RK4: error ~ (omega h)^4 and omega ~ 1/sqrt(l), so error ~ l^-2 at a fixed step.

        def shortest(e):
            return 5.0 * math.sqrt(e / SELECTION_TOLERANCE)

        lines += [f'The default {default:g} s is kept, {chosen / default:g} times finer than '
                  'that, for margin where the table cannot go: the live node hoists, and a '
                  'shorter cable raises every frequency as 1/sqrt(l), so the RK4 error, of '
                  'order (omega h)^4, grows as 1/l^2. The stiffest system, Case I hoisted to '
                  f'5 m, has {e_chosen:.1e} rad at {chosen:g} s and {e_default:.1e} rad at '
                  f'{default:g} s: scaled as 1/l^2, {chosen:g} s would meet the tolerance down '
                  f'to about {shortest(e_chosen):.1f} m of cable, {default:g} s down to about '
                  f'{shortest(e_default):.2f} m. User forces, suspension accelerations and '
                  'retuning add content the table does not cover either.',
                  '',
                  f'The cost is small: at {default:g} s one stepper runs about '
                  f'{speed.get(default, math.nan):.0f} times faster than real time, i.e. '
                  f'{100.0 / speed.get(default, math.nan):.2f} % of one core in real time.']
    elif chosen >= default:
        lines += [f'The default {default:g} s is kept ({chosen / default:g} times finer than '
                  'the rule requires).']
    else:
        lines += [f'The default {default:g} s is coarser than that rule allows: see the '
                  'table and reconsider it.']
    if stiff:
        lines += ['', "The stiff systems (a short absorber, Case I's light absorber between "
                  'two cable segments) have modes at ' + ', '.join(
                      f'{max(r["modes"]):.1f} rad/s ({r["name"]})' for r in stiff)
                  + '; their errors set the limit. RK4 is fourth order: halving the step '
                  'divides the error by about 16 until the reference floor.']
    if result['leapfrog']:
        lines += ['', '## A cheaper scheme at the same cost', '',
                  'A kick-drift-kick leapfrog with one evaluation of the accelerations per '
                  'step (the closing kick reuses the accelerations evaluated with the '
                  'half-step rates) run at h/4 costs the same as RK4 at h (four '
                  'evaluations). Max angle error, rad:', '',
                  '| system | RK4 step h, s | leapfrog at h/4 | RK4 at h |', '|---|---|---|---|']
        for name, step, lf, rk in result['leapfrog']:
            lines.append(f'| {name} | {step:g} | {lf[0]:.1e} | {rk[0]:.1e} |')
        orders = [math.log10(lf[0] / rk[0]) for _, _, lf, rk in result['leapfrog']]
        lines += ['', "The leapfrog's error only halves with the step: the lagged rates in "
                  'the damping and Coriolis terms make it first order on this model. At '
                  f'equal cost RK4 is {math.floor(min(orders)):d} to '
                  f'{math.floor(max(orders)):d} orders of magnitude more accurate; the '
                  "leapfrog's one advantage, no energy drift in very long undamped runs, "
                  'does not matter for a damped, forced crane.']
    return lines


def _steady_section(result):
    """Return the report's section on the step of the batch steady amplitudes, as lines."""
    lines = []
    step_study = result['steady']
    lines += ['', '## Step of the batch steady-state amplitudes', '',
              '`studies.steady_amplitudes` measures max |angle| over the last forcing '
              'periods with a cubic Hermite interpolation between steps. Relative error vs '
              "steps per forcing period, against 640 steps per period, paper's Case III at "
              f'n = 1 (payload {step_study["payload"]:.5f} rad, absorber '
              f'{step_study["absorber"]:.4f} rad after {step_study["settle"]} settling periods '
              'from the linear steady state):',
              '', '| steps per period | payload | absorber |', '|---|---|---|']
    for per_period, payload, absorber in step_study['rows']:
        lines.append(f'| {per_period} | {payload:.1e} | {absorber:.1e} |')
    lines += ['', f'The default is {steady.DEFAULT_STEPS_PER_PERIOD} steps per period (about '
              '1e-4 relative): ample for maps, whose contours resolve a few per cent.', '']
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('--duration', type=float, default=200.0, help='simulated s')
    parser.add_argument('--quick', action='store_true', help='fewer systems and steps')
    parser.add_argument('--output', default=os.path.join(os.path.dirname(__file__), '..',
                                                         'docs', 'integration_accuracy.md'),
                        help="markdown report path, '-' for stdout")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.duration) and args.duration >= 10.0):
        print(f'ERROR: --duration = {args.duration} must be >= 10 s', file=sys.stderr)
        return 1
    command = 'PYTHONPATH=. python3 bench/accuracy_study.py' + (
        ' --quick' if args.quick else '')
    if args.duration != 200.0:
        command += f' --duration {args.duration:g}'
    result = study(args.duration, args.quick, log=lambda s: print(s, file=sys.stderr))
    text = report(result, command)
    if args.output == '-':
        print(text)
    else:
        with open(args.output, 'w') as stream:
            stream.write(text)
        print(f'wrote {os.path.normpath(args.output)}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
