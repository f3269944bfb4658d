"""
The spatial crane: sway in both horizontal axes, the planar model as its exact special case.

- :mod:`~crane_absorber.spatial.model`: the flat parameters built from a planar
  :class:`~crane_absorber.model.Crane` (headings, a second tri-pendulum unit, 3-D inputs) and the
  state layout.
- :mod:`~crane_absorber.spatial.dynamics`: the equations of motion M(q) q'' = f.
- :mod:`~crane_absorber.spatial.integrate`: the RK4 stepper, the batch RK4 and the reference.
- :mod:`~crane_absorber.spatial.linear`: the linearisation about the hanging rest (modes, FRF).
- :mod:`~crane_absorber.spatial.steady`: steady-state amplitudes of batches of spatial cranes.
- :mod:`~crane_absorber.spatial.vector`: its compiled kernel, cranes in SIMD lanes, generated from
  the equations.

The derivation is in ``docs/model.md``, section *Spatial model*.
"""
