"""``python -m gcs_tools`` is the ``sectorpilot`` command."""

from .cli import main

raise SystemExit(main())
