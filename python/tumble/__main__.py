"""``python -m tumble``: the command line."""

from tumble.cli import main

raise SystemExit(main())
