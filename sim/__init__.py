"""sectorpilot simulator: quadrotor dynamics. Never imports ``autopilot``."""
