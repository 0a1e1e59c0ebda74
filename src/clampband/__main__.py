"""``python -m clampband``."""

import sys

try:
    from .cli import main
except KeyboardInterrupt:  # Ctrl-C while importing: the CLI's own handler is not set yet
    sys.stderr.write("interrupted\n")
    sys.exit(130)

sys.exit(main())
