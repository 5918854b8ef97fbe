"""sectorpilot ground tools: the ``sectorpilot`` command line."""
