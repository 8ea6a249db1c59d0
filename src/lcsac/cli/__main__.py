"""`python -m lcsac.cli`."""

from lcsac.cli import main

raise SystemExit(main())
