"""
Moving absorber masses (issue 11 item 4): how large the new terms are, and the energy balance.

1. The default live crane (settings defaults: the tri-pendulum, 5000 kg payload on 20 m,
   M = 300 kg, h1 = 2.787 m, h2 = 2.0 m, c2 = 181 N m s/rad in the bearing), forced by the
   default side force, swinging in its steady state; then the lower arm mass is retuned to
   h1 - 0.25 m at the default ``tuning.mass_speed`` (0.05 m/s) and
   ``tuning.mass_acceleration``. Printed: the coefficient ratio J' / c2 at full mass speed, and
   over the move the RMS of the J' th2' torque against the RMS of the damper torque
   c2 (th2' - th1'), from the sub-steps of the live engine's rig.
2. The energy balance of ``test/test_moving_masses.py`` and ``test/spatial/
   test_spatial_moving.py`` (smooth arm motion, no damping, no forcing, still suspension,
   constant cable): how closely E(t) - E(0) equals the actuators' work from point-mass
   kinematics, and by how much it misses with the rate fields zeroed (the quasi-static
   update), as fractions of the largest |W|.
3. The rig tests of ``test/live/test_moving_rig.py`` and ``test/spatial/test_spatial_moving.py``:
   the rig (planar, and spatial with two units) through a retune move against the point-mass
   Lagrangian stepped by the same RK4 along the rig's arm motion, and the same with the masses
   held within each step (the quasi-static update): the largest state differences, rad.

Usage::

    PYTHONPATH=.:test:test/spatial python3 bench/bench_moving_masses.py [--no-balance]
"""

import argparse
import sys

from crane_absorber import dynamics
from crane_absorber.live import settings as live_settings
from crane_absorber.live.hoist import HoistController
from crane_absorber.live.rig import CraneRig, rest_state
import numpy as np


def torque_ratio(settle=60.0, drop=0.25):
    """Run the default live crane through a retune move; return the ratios and the move."""
    settings = live_settings.complete_settings({})
    crane, force = live_settings.build_crane(settings)
    hoist = HoistController(settings['payload.cable_length'], settings['hoist.max_speed'],
                            settings['hoist.max_acceleration'])
    speed = settings['tuning.mass_speed']
    rig = CraneRig(crane, force, hoist, step=settings['step'], mass_speed=speed,
                   mass_acceleration=settings['tuning.mass_acceleration'],
                   state=rest_state(settings['payload.initial_angle']), baseline=False)
    for _ in range(int(settle / rig.h)):
        rig.step()
    h1 = crane.absorber.arm_length
    rig.set_crane(crane.with_absorber(arm_length=h1 - drop))
    inertial, damper = [], []
    for _ in range(10 * int(drop / speed / rig.h)):
        rig.step()
        p = rig.params
        if dynamics.masses_move(p):
            _, _, w1, w2 = rig.state
            inertial.append(p.inertia_rate * w2)
            damper.append(p.c2 * (w2 - p.relative * w1))
        elif inertial:
            break
    arm = crane.absorber
    coefficient = 2.0 * arm.arm_mass * h1 * speed / arm.damping
    inertial, damper = np.array(inertial), np.array(damper)
    rms = float(np.sqrt(np.mean(inertial ** 2)) / np.sqrt(np.mean(damper ** 2)))
    return coefficient, rms, len(inertial) * rig.h, h1, speed


def balance_rows():
    """Rows (model, case, closure, miss) of the energy balance tests' runs."""
    from test_moving_masses import energy_balance
    from test_spatial_moving import energy_balance as spatial_energy_balance

    def miss(gained, work, *_):
        return np.max(np.abs(gained - work)) / np.max(np.abs(work))

    rows = [('planar', case, *(miss(*energy_balance(case, rates)) for rates in (True, False)))
            for case in ('case1', 'case2', 'case3')]
    rows += [('spatial', variant, *(miss(*spatial_energy_balance(variant, rates))
                                    for rates in (True, False)))
             for variant in ('case1', 'case2', 'case3_heading', 'case3_two_units')]
    return rows


def rig_rows():
    """Rows (rig, seconds, |rig - point masses|, |quasi-static - point masses|), rad."""
    from crane_absorber.live.hoist import HoistController as Hoist
    from crane_absorber.live.spatial_rig import SpatialRig
    from moving_oracles import crane_and_force, oracle_rk4, run_retune, STEP
    from spatial_oracles import SpatialPointMasses
    from test_dynamics import PointMasses

    crane, force = crane_and_force()
    rows = []
    x0 = (0.2, 0.15, 0.0, 0.1)
    rig = CraneRig(crane, force, Hoist(20.0, 0.5, 0.3), step=STEP, mass_speed=0.2,
                   mass_acceleration=0.5, baseline=False, state=x0)
    plan, states = run_retune(rig, crane.absorber.arm_length + 0.3, 200)
    oracle = PointMasses(crane, force, motion={'arm_length': None})
    want = oracle_rk4(oracle, x0, plan)
    rows.append(('planar', 200 * STEP, np.max(np.abs(states - want)),
                 np.max(np.abs(oracle_rk4(oracle, x0, plan, frozen=True) - want))))
    x0 = (0.2, -0.1, 0.15, 0.1, 0.0, 0.05, 0.1, -0.2)
    rig = SpatialRig(crane, force, Hoist(20.0, 0.5, 0.3), heading=0.7, second_unit=True,
                     force_heading=0.3, step=STEP, mass_speed=0.2, mass_acceleration=0.5,
                     baseline=False, state=x0)
    plan, states = run_retune(rig, crane.absorber.arm_length - 0.2, 24)
    oracle = SpatialPointMasses(crane, force, heading=0.7, second_unit=True, force_heading=0.3,
                                motion={'arm_length': None})
    want = oracle_rk4(oracle, x0, plan)
    rows.append(('spatial', 24 * STEP, np.max(np.abs(states - want)),
                 np.max(np.abs(oracle_rk4(oracle, x0, plan, frozen=True) - want))))
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    parser.add_argument('--no-balance', action='store_true', help='only the torque ratio')
    args = parser.parse_args(argv)
    coefficient, rms, moving, h1, speed = torque_ratio()
    print(f'default crane, lower arm mass moved from h1 = {h1:.3f} m by -0.25 m at {speed} '
          f'm/s ({moving:.2f} s of motion):')
    print(f"  J' / c2 at full mass speed (2 M h1 h1' / c2):       {coefficient:.3f}")
    print(f"  RMS of J' th2' / RMS of c2 (th2' - th1') over the move: {rms:.3f}")
    if args.no_balance:
        return 0
    print('energy balance, max |E - E0 - W| / max |W| (16 s of smooth arm motion):')
    print(f'  {"model":8s} {"case":16s} {"with the rates":>15s} {"rates zeroed":>13s}')
    for kind, case, closed, missed in balance_rows():
        print(f'  {kind:8s} {case:16s} {closed:15.1e} {missed:13.2f}')
    print('the rig through a retune move against the point masses on its arm motion, rad:')
    for kind, seconds, rig_error, held_error in rig_rows():
        print(f'  {kind:8s} {seconds:.2f} s: rig {rig_error:.1e}, '
              f'masses held within a step {held_error:.1e}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
