"""The live engine: settings table, hoist controller, pacing, stepping (no ROS)."""
