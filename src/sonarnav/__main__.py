"""``python -m sonarnav`` runs the command-line tool."""

from sonarnav.cli import main

raise SystemExit(main())
