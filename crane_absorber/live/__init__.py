"""
The live engine, without ROS: settings, hoist, pacing, retuning, the rig and LiveSim.

=================  ==========================================================================
module             what lives there
=================  ==========================================================================
``settings``       the settings table, :func:`check_value`, :func:`complete_settings`,
                   :func:`check_consistency`, :func:`build_crane`
``hoist``          :class:`HoistController`
``pacing``         :class:`Pacer`, :class:`RateMeter` (the real-time loop's bookkeeping)
``retune``         :class:`RetuneGrid`: a retune mode on a grid of cable lengths, cached
``rig``            :class:`CraneRig`: the crane and its baseline on the hoist, stepped; the
                   one time-domain engine (the live node and the offline descent drive it)
``outputs``        :class:`Telemetry`, :class:`Geometry`, the diagnostic statuses
``engine``         :class:`LiveSim`: settings, validated command queue, outputs
=================  ==========================================================================
"""
